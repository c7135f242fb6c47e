"""The routes ``python -m validate control`` runs: leglab's map (ideal servos, the controller's design),
MuJoCo and Drake by default, and leglab's map with the engines' servo law on request."""

ROUTES = ("leglab", "mujoco", "drake")  # the default routes
ANALYTIC_ROUTES = ("leglab", "leglab_servo")  # leglab's map: ideal servos, and the engines' servo law (slow: BDF)
ALL_ROUTES = ROUTES + ("leglab_servo",)
IDEAL_SERVO_ROUTES = ("leglab",)  # the others' servos are finite: they regulate control.reference_reading's y*
