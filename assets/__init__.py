"""Package data: MJCF assets (installed as ``robosubtask_env.assets``)."""
