# One accepted execution parameterisation.
NamedValues[] parameters
# F's predicted success at the sample (NaN when F was not asked: r_minus)
float64 success_mean
float64 success_std
# the severity model's predicted risk of a severe failure (NaN: the model has no severity model)
float64 severe_risk
# the qualitative mode the context selected
string mode
# the stored sample's id (GET /v1/samples/{id}/why explains it)
uint64 sample_id
