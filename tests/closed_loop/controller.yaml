# The controller of tests/closed_loop.rs: rotor-centre model and a small budget, so that a
# debug build keeps up with sim time; the plant keeps gq4x4 (a deliberate reality gap).
layout: ../../config/layouts/hornsrev1.yaml
objective: {rotor_average: centre}
control: {budget_evaluations: 3000, filter_seconds: 20.0}
