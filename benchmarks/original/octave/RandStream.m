% Stand-in for MATLAB's RandStream, enough for SCARLET-1.0 under GNU Octave.
% The original only calls RandStream.getGlobalStream() and then RNG.rand(m, n);
% Octave has one global generator per distribution, so the "stream" forwards
% to the global rand.  Written for the scarlet reference harness.
classdef RandStream
  methods (Static)
    function stream = getGlobalStream ()
      stream = RandStream ();
    end
  end
  methods
    function values = rand (~, varargin)
      values = builtin ('rand', varargin{:});
    end
  end
end
