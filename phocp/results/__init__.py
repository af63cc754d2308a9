"""The results layer: :class:`~.result.Result` (named arrays on a time grid, saved and loaded)
and what is read off one: the momentum split into inertia, air, gravity and stand (:mod:`.split`)."""
