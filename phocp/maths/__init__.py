"""The maths layer: SE(3) (:mod:`.lie`) and the 6x6 generalised inertia (:mod:`.inertia`),
pure functions of floats, arrays or CasADi symbols. It imports nothing of phocp."""
