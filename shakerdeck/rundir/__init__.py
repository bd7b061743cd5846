"""The run folder's files: manifest, status, restarts and dumps; one reader each."""
