% Driver of the scarlet reference harness: runs one patched SCARLET-1.0 figure
% script (environment SCARLET_SCRIPT, e.g. scriptFig17) for the seed in
% SCARLET_SEED and writes the final aggregate to SCARLET_DUMP (MAT v7):
%   spheres          [particle, x, y, z, r] of every sphere (particle 1 = core)
%   hull_points      [particle, x, y, z] of each particle mesh's convex hull
%   particle_volume  mesh volume of each particle (divergence theorem)
%   porosity, vol_int, vol_ext, agg_size   the original's calculatePorosity_old
%   wall_s           wall time of the script (growth plus final porosity)
% Run from the patched checkout's source_code folder.
set (0, 'defaultfigurevisible', 'off');
% the script starts with "clear all": keep the start time in the environment
setenv ('SCARLET_STARTED', sprintf ('%.6f', time ()));
eval (getenv ('SCARLET_SCRIPT'));
wall_s = time () - str2double (getenv ('SCARLET_STARTED'));
seed = str2double (getenv ('SCARLET_SEED'));
packing = output_st.packing_info;
porosity = packing.porosity;
vol_int = packing.vol_int;
vol_ext = packing.vol_ext;
agg_size = packing.size;
aggregate = output_st.aggregate;
spheres = zeros (0, 5);
hull_points = zeros (0, 4);
particle_volume = zeros (numel (aggregate), 1);
for particle = 1:numel (aggregate)
  body = aggregate(particle).s_Object;
  centres = [body.sphere_struct.x_c(:), body.sphere_struct.y_c(:), body.sphere_struct.z_c(:)];
  spheres = [spheres; repmat(particle, rows (centres), 1), centres, body.sphere_struct.r(:)];
  vertices = body.fv.vertices;
  faces = body.fv.faces;
  corner_a = vertices(faces(:, 1), :);
  corner_b = vertices(faces(:, 2), :);
  corner_c = vertices(faces(:, 3), :);
  particle_volume(particle) = sum (dot (corner_a, cross (corner_b, corner_c, 2), 2)) / 6;
  hull = unique (convhulln (vertices)(:));
  hull_points = [hull_points; repmat(particle, numel (hull), 1), vertices(hull, :)];
end
octave_version = version ();
save ('-v7', getenv ('SCARLET_DUMP'), 'spheres', 'hull_points', 'particle_volume', ...
      'porosity', 'vol_int', 'vol_ext', 'agg_size', 'wall_s', 'seed', 'octave_version');
