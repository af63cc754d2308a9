"""The system layer: a model assembled into the implicit DAE of index one and its sparse form
(:mod:`.assemble`), and CasADi functions turned into C once (:mod:`.compile`)."""
