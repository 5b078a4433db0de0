"""MJCF assets of mjxswarm (the repository folder xml/, installed as mjxswarm.xml)."""
