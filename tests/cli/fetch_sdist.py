#!/usr/bin/env python3
"""Fetch a source archive, verify its SHA-256, and extract one folder of it.

    fetch_sdist.py URL SHA256 FOLDER_IN_ARCHIVE DEST

Used by tests/cli/sundials7.sh for the SUNDIALS 7 source.  The archive is
read into memory (a few MB), checked before anything is written, and its
members are extracted only if each is a regular file or a folder whose path
stays under FOLDER_IN_ARCHIVE (no absolute paths, no "..", no links, no
devices).  DEST is written through a temporary folder renamed at the end, so
a failure leaves no partial tree.  Exit status 0 on success, 1 otherwise,
with the reason on stderr.
"""
import hashlib
import io
import os
import shutil
import sys
import tarfile
import time
import urllib.error
import urllib.request

ATTEMPTS = 3
TIMEOUT_S = 60


def fetch(url):
    last = None
    for attempt in range(1, ATTEMPTS + 1):
        try:
            with urllib.request.urlopen(url, timeout=TIMEOUT_S) as r:
                return r.read()
        except urllib.error.HTTPError as e:
            if 400 <= e.code < 500:  # the server's answer, not a glitch: no retry
                raise OSError("cannot download %s: %s" % (url, e))
            last = e
            print("fetch_sdist: attempt %d of %d: %s" % (attempt, ATTEMPTS, e), file=sys.stderr)
            time.sleep(2 * attempt)
        except OSError as e:  # URLError, timeouts and resets are OSErrors
            last = e
            print("fetch_sdist: attempt %d of %d: %s" % (attempt, ATTEMPTS, e), file=sys.stderr)
            time.sleep(2 * attempt)
    raise OSError("cannot download %s: %s" % (url, last))


def safe_members(tar, folder):
    prefix = folder.rstrip("/") + "/"
    chosen = []
    for m in tar.getmembers():
        if m.name != folder and not m.name.startswith(prefix):
            continue
        rel = m.name[len(prefix):] if m.name != folder else ""
        parts = rel.split("/") if rel else []
        if os.path.isabs(m.name) or ".." in parts:
            raise ValueError("unsafe path in archive: %r" % m.name)
        if not (m.isfile() or m.isdir()):
            raise ValueError("not a file or folder in archive: %r" % m.name)
        chosen.append((m, rel))
    if not chosen:
        raise ValueError("archive has no folder %r" % folder)
    return chosen


def extract(data, folder, dest):
    tmp = dest + ".tmp"
    shutil.rmtree(tmp, ignore_errors=True)
    os.makedirs(tmp)
    with tarfile.open(fileobj=io.BytesIO(data), mode="r:*") as tar:
        for m, rel in safe_members(tar, folder):
            path = os.path.join(tmp, rel)
            if m.isdir():
                os.makedirs(path, exist_ok=True)
                continue
            os.makedirs(os.path.dirname(path), exist_ok=True)
            src = tar.extractfile(m)
            with open(path, "wb") as out:
                shutil.copyfileobj(src, out)
            os.chmod(path, 0o755 if m.mode & 0o111 else 0o644)
    shutil.rmtree(dest, ignore_errors=True)
    os.rename(tmp, dest)


def main(argv):
    if len(argv) != 5:
        print("usage: " + __doc__.strip().splitlines()[2].strip(), file=sys.stderr)
        return 2
    url, want, folder, dest = argv[1:]
    try:
        data = fetch(url)
        got = hashlib.sha256(data).hexdigest()
        if got != want.lower():
            print("fetch_sdist: %s: SHA-256 %s, expected %s" % (url, got, want), file=sys.stderr)
            return 1
        extract(data, folder, dest)
    except (OSError, ValueError, tarfile.TarError) as e:
        print("fetch_sdist: %s" % e, file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
