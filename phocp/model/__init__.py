"""The model layer: what the user describes, as data. Time profiles (:mod:`.profiles`),
joints (:mod:`.joints`), drives (:mod:`.drives`) and the tree of bodies with its validation
(:mod:`.tree`); the air it is handed lives in :mod:`phocp.aero`. No solver is touched here."""
