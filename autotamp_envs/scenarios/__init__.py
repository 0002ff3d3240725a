"""One small module per scenario; the registry in :mod:`autotamp_envs` names them."""
