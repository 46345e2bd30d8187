#!/usr/bin/env python3
"""dbc_for_node.py [--no-broadcast] DBC NODE [NODE...] - a DBC for other nodes.

data/sparky.dbc defines node 1's messages (node 1 owns ids 0x20..0x3F:
command ids 0..31; the DBC's comment says which of them are used); node N
uses id = N << 5 | (id & 0x1F).  This prints one DBC holding every message
of each NODE given, its ids moved, its name suffixed with the node
("Heartbeat" becomes "Heartbeat_n5"), and the broadcast messages (node 0:
EstopBroadcast, id 0, and Sync, id 1) once, unless --no-broadcast.  Distinct names and ids make the outputs merge with each
other and with data/sparky.dbc without cantools' "Overwriting message"
warnings (give --no-broadcast to every DBC merged with one that already has
EstopBroadcast, such as data/sparky.dbc):

    python3 firmware/proto/dbc_for_node.py data/sparky.dbc 5 7 > bus.dbc
    python3 firmware/proto/dbc_for_node.py --no-broadcast data/sparky.dbc 5 > node5.dbc

Exit 2 on a bad command line (a node outside 1..63, one given twice).
"""
import copy
import sys

import cantools


def usage():
    print("usage: dbc_for_node.py [--no-broadcast] DBC NODE [NODE...] (NODE 1..63, each once)",
          file=sys.stderr)
    return 2


def node_messages(template, node):
    out = []
    for m in template:
        if m.frame_id >> 5 == 0:
            continue  # a broadcast message (node 0): once, below
        n = copy.deepcopy(m)
        n.frame_id = (node << 5) | (m.frame_id & 0x1F)
        n.name = f"{m.name}_n{node}"
        out.append(n)
    return out


def main(argv):
    args = argv[1:]
    broadcast = "--no-broadcast" not in args
    args = [a for a in args if a != "--no-broadcast"]
    if len(args) < 2 or any(not a.isdigit() or not 1 <= int(a) <= 63 for a in args[1:]):
        return usage()
    nodes = [int(a) for a in args[1:]]
    if len(set(nodes)) != len(nodes):
        return usage()
    db = cantools.database.load_file(args[0])
    template = list(db.messages)
    messages = [m for m in template if m.frame_id >> 5 == 0] if broadcast else []
    for node in nodes:
        messages += node_messages(template, node)
    db.messages[:] = messages
    db.refresh()
    sys.stdout.write(db.as_dbc_string())
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
