"""The outputs layer: what reads models and results and writes for people. Figures
(:mod:`.viz`), the browser view (:mod:`.viewer`), URDF in and out (:mod:`.urdf`), the problem
scripts' summaries (:mod:`.report`), Dask maps (:mod:`.sweep`) and the ``phocp`` command
(:mod:`.cli`). Nothing below imports them at module level."""
