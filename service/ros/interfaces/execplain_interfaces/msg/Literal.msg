# One precondition literal of the mode, checked against the grounded state.
string relation
# the required value and the value in clingo's model of the grounded state: "true"/"false" for a boolean relation, the value's name for an ordinal one
string expected
string actual
bool holds
# signed distance of the relation's quantity to the literal's region (positive: inside), in the quantity's unit
float64 margin
string text
