"""Named experiments: the registry (``presets``), each thesis chapter's presets (``ch3`` to
``ch7``) and the built-in demo (``demo``)."""
