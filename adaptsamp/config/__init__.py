"""Config: a study's YAML read, checked against its schema, and its errors worded.

literals (what text is a number) -> yaml (YAML 1.2 text to plain data) -> errors
(every problem, one line each, located at its key) -> schema (the typed config)
-> loading (a file and its ``--set`` overrides to a :class:`StudyConfig`).

Importing this package loads nothing: each module is imported where it is used,
so that ``adaptsamp validate`` stays light.
"""
