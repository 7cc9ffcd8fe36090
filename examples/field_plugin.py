"""A new field as its own package: install examples/field_plugin (a hot spot of
temperature, 30 lines) into a throwaway environment, see it in ``adaptsamp list``, and run
a small study on it from YAML. The environment in use is left as it was.
"""

import tempfile
from pathlib import Path

from adaptsamp.testing import ThrowawayEnvironment

PLUGIN = Path(__file__).resolve().parent / "field_plugin"
STUDY = """\
name: hotspot
field: {name: hotspot, rise: 12, width: 1.5}
scenarios: {RW: {team: {battery_s: 80}}}
sweep: {scenarios: [RW], variants: [MaxMean, MaxVar, baseline], sources: [[6, 9]]}
"""

with tempfile.TemporaryDirectory() as tmp:
    env = ThrowawayEnvironment(Path(tmp) / "env")
    env.install(PLUGIN)
    listed = env.adaptsamp("list", "field").stdout
    print(next(line for line in listed.splitlines() if "hotspot" in line).strip())
    config = Path(tmp) / "hotspot.yaml"
    config.write_text(STUDY)
    done = env.adaptsamp("run", str(config), "--out", str(Path(tmp) / "out"), "--jobs", "1")
    if done.returncode != 0:
        raise SystemExit(done.stderr)
    print(done.stdout.split("\n\n")[0])  # the summary table
