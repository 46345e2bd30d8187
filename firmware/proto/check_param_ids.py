#!/usr/bin/env python3
"""check_param_ids.py DBC FW_PARAMS_H FW_PARAMS_C - the DBC's ParamId value
tables name the parameters of the firmware's own table.

The value tables are generated from firmware/params/gen_params.py's list
(make regen); the firmware's table (fw_param_table in fw_params.c, ids from
the enum in fw_params.h) is written by hand.  Fails (exit 1, one line per
difference) unless every ParamId value table has exactly the firmware's
ids, each with the firmware's name, and every ParamId comment gives each
id the firmware's unit.
"""
import re
import sys

import cantools


def enum_ids(h_text):
    body = re.search(r"enum \{\s*(FW_PARAM_M1.*?)\};", h_text, re.S).group(1)
    ids, nxt = {}, 0
    for name, val in re.findall(r"(FW_PARAM_[A-Z0-9_]+)\s*(?:=\s*(\d+))?\s*,?", body):
        nxt = int(val) if val else nxt
        ids[name] = nxt
        nxt += 1
    return ids


def fw_table(h_text, c_text):
    ids = enum_ids(h_text)
    rows = re.findall(r'\{"([^"]+)", "([^"]*)",[^{}]*?(FW_PARAM_[A-Z0-9_]+),', c_text)
    table = {ids[e]: (name, unit) for name, unit, e in rows if e != "FW_PARAM_DIV_FIRST"}
    # The rate dividers: DIV(name, FW_PER_x), id FW_PARAM_DIV_FIRST + x's index.
    per = re.search(r"typedef enum fw_periodic \{(.*?)\}", h_text, re.S).group(1)
    order = re.findall(r"(FW_PER_[A-Z0-9_]+)", per)
    for name, e in re.findall(r'DIV\("([^"]+)", (FW_PER_[A-Z0-9_]+)\)', c_text):
        table[ids["FW_PARAM_DIV_FIRST"] + order.index(e)] = (name, "")
    return table


def norm_unit(u):
    return {"": "-", "Nm": "N*m", "Nm/s": "N*m/s"}.get(u, u)


def main(argv):
    if len(argv) != 4:
        print("usage: check_param_ids.py DBC FW_PARAMS_H FW_PARAMS_C", file=sys.stderr)
        return 2
    db = cantools.database.load_file(argv[1])
    with open(argv[2], encoding="utf-8") as f:
        h = f.read()
    with open(argv[3], encoding="utf-8") as f:
        c = f.read()
    table = fw_table(h, c)
    bad = []
    sigs = [(m, s) for m in db.messages for s in m.signals if s.name == "ParamId"]
    for m, s in sigs:
        choices = {int(k): str(v) for k, v in (s.choices or {}).items()}
        if set(choices) != set(table):
            bad.append(f"{m.name}.ParamId: ids {sorted(set(choices) ^ set(table))} in one list only")
        for i, (name, unit) in sorted(table.items()):
            if choices.get(i, name) != name:
                bad.append(f"{m.name}.ParamId: id {i} is '{choices[i]}' in the DBC, '{name}' in the firmware")
            if f"{i} {name} [{norm_unit(unit)}]" not in (s.comment or ""):
                bad.append(f"{m.name}.ParamId: the comment does not give id {i} as '{name} [{norm_unit(unit)}]'")
    for b in bad:
        print("FAIL: " + b)
    print(f"{len(sigs)} ParamId signals checked against {len(table)} firmware parameters, {len(bad)} problems")
    return 1 if bad or not sigs or not table else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
