# A context field or a parameter: its name and its numbers (one number for a scalar).
string name
float64[] values
