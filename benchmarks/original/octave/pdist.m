% Stand-in for pdist (statistics package) with the Euclidean metric: the
% condensed vector of pairwise distances between the rows of points, in
% MATLAB's order (1-2, 1-3, ..., 2-3, ...).  Written for the scarlet harness.
function distances = pdist (points)
  n = rows (points);
  [later, earlier] = find (tril (true (n), -1));
  offsets = points(earlier, :) - points(later, :);
  distances = sqrt (sum (offsets .^ 2, 2)).';
end
