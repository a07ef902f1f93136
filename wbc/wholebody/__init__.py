"""Whole-body control of a mobile manipulator in the reduced velocities nu = (v, omega, rates).

* :mod:`wbc.wholebody.tasks`: what the robot should do, each an error e(q) and its Jacobian
  de/dt = J nu, with a gain [1/s] and a weight.
* :mod:`wbc.wholebody.limits`: what it must not do, each a set of linear inequalities G nu <= h.

Both act on a :class:`wbc.configuration.Configuration`; the base enters through its admissible
directions v = S nu only (:class:`wbc.kinematics.ReducedCoordinates`), so no task or limit can
ask the base to slide sideways.
"""
