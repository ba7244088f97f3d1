"""The Python client of the REST service: sample, explain a rejection, record the outcome, learn.

execplain serve --port 8000 &
python docs/examples/ros2/client_example.py http://127.0.0.1:8000
"""

import sys

from execplain.client import Client
from execplain.rules.errors import InputError

url = sys.argv[1] if len(sys.argv) > 1 else "http://127.0.0.1:8000"
context = {"handle_min": [0.71, -0.21, 0.58], "handle_max": [0.89, 0.18, 0.69]}

with Client(url, api_key=None, timeout=10.0) as c:
    drawer = c.models(object="drawer_handle").items[0]
    result = c.sample(drawer.id, context, count=3, seed=7)
    for s in result.samples:
        print(s.id, s.parameters, f"F = {s.success_mean:.2f}")

    why = c.explain(drawer.id, context, {"dx": 0.3, "dy": 0.0, "dz": 0.0})
    print(why.text)
    if why.counterfactual is not None:
        print("counterfactual:", why.counterfactual.changed)

    best = result.samples[0]
    (eid,) = c.record(
        {
            "action": "grasp_handle",
            "object": "drawer_handle",
            "context": context,
            "parameters": best.parameters,
            "success": True,
            "source": "robot",
            "robot_id": "robot1",
            "model_id": drawer.id,
        }
    )
    print("recorded experience", eid)

    try:
        c.sample(drawer.id, {"handle_min": [0.7, 0.1], "handle_max": [0.9, 0.2, 0.7]})
    except InputError as err:
        print("refused:", err.field, "-", err.message)

    model = c.learn("grasp_handle", "drawer_handle")
    print("learned model", model.id, "version", model.version, "from", model.n_experiences, "experiences")
