"""playcall's benchmark generators, the omega bridge and the runner (``./run bench``)."""
