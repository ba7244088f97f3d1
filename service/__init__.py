"""The edges of execplain: the command line, the REST service and its store."""
