# A candidate cause of a failed execution.
# the literals that should have held, each as relation=value
string[] literals
float64 confidence
# the parameter to change first (empty: set by the context)
string parameter
string text
