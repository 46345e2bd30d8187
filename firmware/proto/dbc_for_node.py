#!/usr/bin/env python3
"""dbc_for_node.py DBC NODE - print the DBC with its ids moved to node NODE.

data/sparky.dbc defines node 1 (ids 0x20..0x3F); node N uses
id = N << 5 | (id & 0x1F).  EstopBroadcast (id 0) stays.  To decode another
node's traffic:  python3 firmware/proto/dbc_for_node.py data/sparky.dbc 5 > node5.dbc
"""
import sys

import cantools


def main(argv):
    if len(argv) != 3 or not argv[2].isdigit() or not 1 <= int(argv[2]) <= 63:
        print("usage: dbc_for_node.py DBC NODE (1..63)", file=sys.stderr)
        return 2
    node = int(argv[2])
    db = cantools.database.load_file(argv[1])
    for m in db.messages:
        if m.frame_id != 0:
            m.frame_id = (node << 5) | (m.frame_id & 0x1F)
    db.refresh()
    sys.stdout.write(db.as_dbc_string())
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
