% Stand-in for MATLAB's convexHull(delaunayTriangulation): facets and enclosed
% volume of the convex hull of the triangulation's points (Qhull via convhulln).
% Written for the scarlet reference harness.
function [facets, volume] = convexHull (triangulation)
  [facets, volume] = convhulln (triangulation.Points);
end
