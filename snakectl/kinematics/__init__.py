"""The snake's equations: the kinematic model (9)-(15) (:mod:`~snakectl.kinematics.snake`) and
the tracking-error system (16)-(20) with its fields Z1..Z5 and their closed-form flows
(:mod:`~snakectl.kinematics.error_system`)."""
