% Stand-in for MATLAB's delaunayTriangulation, as far as SCARLET-1.0 uses it:
% the only use is convexHull(delaunayTriangulation(points)), so the object
% only needs to carry its points.  Written for the scarlet reference harness.
function triangulation = delaunayTriangulation (points)
  triangulation = struct ('Points', points);
end
