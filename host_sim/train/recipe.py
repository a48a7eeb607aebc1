#!/usr/bin/env python3
"""Reads recipe.json (the PPO recipe: Table 4, the options every stage shares, the stages) for
regenerate-weights.sh.

  recipe.py FILE stages [--smoke]          one line per stage: NAME RUN UNTIL UNTIL_ENV
  recipe.py FILE args NAME [KEY=VALUE...]  the stage's quadfx-train policy options (the shared
                                           ones first), NUL-separated, {KEY} replaced by VALUE
A malformed recipe is an error naming the file and the entry (exit status 2).
"""
import json
import re
import sys


def fail(msg):
    print(f"recipe.py: {msg}", file=sys.stderr)
    sys.exit(2)


def load(path):
    try:
        with open(path) as f:
            r = json.load(f)
    except (OSError, ValueError) as e:
        fail(f"{path}: {e}")
    for key, kind in (("ppo", dict), ("policy", list), ("stages", list)):
        if not isinstance(r.get(key), kind):
            fail(f"{path}: '{key}' missing or not a {kind.__name__}")
    last = 0
    names = set()
    for i, s in enumerate(r["stages"]):
        where = f"{path}: stages[{i}]"
        for key, kind in (("name", str), ("run", str), ("until", int), ("until_env", str), ("args", list)):
            if not isinstance(s.get(key), kind):
                fail(f"{where}: '{key}' missing or not a {kind.__name__}")
        if s["name"] in names:
            fail(f"{where}: stage name '{s['name']}' repeated")
        names.add(s["name"])
        if s["until"] <= last:
            fail(f"{where} ({s['name']}): until {s['until']} not above the previous stage's {last}")
        last = s["until"]
        if not all(isinstance(a, str) for a in s["args"]):
            fail(f"{where} ({s['name']}): every arg must be a string")
    return r


def main(argv):
    if len(argv) < 3:
        fail("usage: recipe.py FILE stages | args NAME [KEY=VALUE...]")
    r = load(argv[1])
    if argv[2] == "stages":
        for s in r["stages"]:
            print(s["name"], s["run"], s["until"], s["until_env"])
        return
    if argv[2] != "args" or len(argv) < 4:
        fail(f"unknown command {' '.join(argv[2:])}")
    stage = next((s for s in r["stages"] if s["name"] == argv[3]), None)
    if stage is None:
        fail(f"{argv[1]}: no stage '{argv[3]}'")
    values = dict(kv.split("=", 1) for kv in argv[4:])

    def subst(a):
        def one(m):
            if m.group(1) not in values:
                fail(f"{argv[1]}: stage {stage['name']}: no value for {{{m.group(1)}}}")
            return values[m.group(1)]
        return re.sub(r"\{(\w+)\}", one, a)

    sys.stdout.write("".join(subst(a) + "\0" for a in r["policy"] + stage["args"]))


if __name__ == "__main__":
    main(sys.argv)
