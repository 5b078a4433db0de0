"""Named experiments: the thesis presets (``presets``) and the built-in demo (``demo``)."""
