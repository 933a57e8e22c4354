"""Files: the strict YAML reader, world files, study files, per-frame traces, generated worlds.

:mod:`walker.files.worldfile` (``load_world``) is the schema of world files, built on
:mod:`walker.files.yamlfile` (strict YAML into located values), :mod:`walker.files.worldcheck`
(the geometry checks) and :mod:`walker.files.envfile` (the environments and the environment files
they include); :mod:`walker.files.studyfile` reads study files; :mod:`walker.files.trace`
writes per-frame traces; :mod:`walker.files.worldgen` draws random valid worlds.
"""
