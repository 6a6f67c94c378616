"""Time: the marker timeline with its gaps and the file's events, and the playback clock."""
