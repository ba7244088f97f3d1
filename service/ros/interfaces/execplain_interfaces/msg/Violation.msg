# A precondition literal that does not hold: the relation, its required and its actual value
# ("true"/"false" for a boolean relation, the value's name for an ordinal one), and clingo's atom.
string relation
string expected
string actual
string atom
