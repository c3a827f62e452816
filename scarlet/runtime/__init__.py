"""How a run uses the machine: optional compiled kernels, the memory check, progress
bars and the resumable parallel task runner."""
