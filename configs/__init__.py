"""The bundled YAML: scenarios, agent configs and sweeps. Installed as ``seg_env.configs`` and
read through :mod:`seg_env.resources`; this file only makes the folder a package."""
