#!/usr/bin/python3
"""Runs refine-mesh on a generated corpus of malformed inputs aimed at memory and time.

Every supported format gets headers that claim huge sizes, compressed streams that expand
enormously, counts that disagree with the file size, sparse files, devices and FIFOs. Each case
runs in its own child (one at a time) with a timeout; its peak RSS comes from wait4's rusage.
A row per case: name, file size, exit code, peak RSS, first line of stderr. Flags: an exit code
other than 2 (4 is a bug), a signal, a timeout, peak RSS over 1 GB (files under 10 MB) or over
twice what a valid file of the claimed size needs, any output file written. Exits 1 if any
case is flagged.

    tests/tools/malformed_memory.py [--build build/release] [--only SUBSTRING] [--fixtures]

--fixtures adds the newest copy of each test fixture directory the test suite left in the
temporary directory (refine-test-*; run ctest with REFINE_KEEP_TEST_FILES=1 first); those may be
valid, so only exit 4, signals, timeouts and
memory count there.
"""
import argparse
import os
import resource
import shutil
import signal
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import malformed_corpus  # noqa: E402

MB = 1 << 20
TIMEOUT_S = 60
SMALL_FILE = 10 * MB
SMALL_FILE_RSS_LIMIT = 1024 * MB
# Address-space cap of each child, so a runaway case fails (exit 4 or a signal: flagged)
# instead of taking the memory of a machine shared with others.
ADDRESS_SPACE_CAP = 8 << 30


def apparent_size(path):
    try:
        if os.path.isdir(path):
            return sum(os.path.getsize(os.path.join(path, f)) for f in os.listdir(path)
                       if os.path.isfile(os.path.join(path, f)))
        st = os.stat(path)
        return st.st_size if os.path.isfile(path) else 0
    except OSError:
        return 0


def limit_child():
    resource.setrlimit(resource.RLIMIT_AS, (ADDRESS_SPACE_CAP, ADDRESS_SPACE_CAP))


def run_case(binary, volume, mesh, out_dir, stderr_path):
    """(exit code or -signal or None on timeout, peak RSS bytes, seconds)."""
    out = os.path.join(out_dir, "out.off")
    with open(stderr_path, "wb") as err:
        child = subprocess.Popen([binary, volume, mesh, "-q", "-o", out], stdin=subprocess.DEVNULL,
                                 stdout=subprocess.DEVNULL, stderr=err, preexec_fn=limit_child,
                                 start_new_session=True)
    start = time.monotonic()
    while True:
        pid, status, usage = os.wait4(child.pid, os.WNOHANG)
        if pid:
            break
        if time.monotonic() - start > TIMEOUT_S:
            os.killpg(child.pid, signal.SIGKILL)
            pid, status, usage = os.wait4(child.pid, 0)
            child.returncode = 0
            return None, usage.ru_maxrss * 1024, time.monotonic() - start
        time.sleep(0.02)
    child.returncode = 0  # reaped here; keeps Popen from waiting again
    code = os.WEXITSTATUS(status) if os.WIFEXITED(status) else -os.WTERMSIG(status)
    return code, usage.ru_maxrss * 1024, time.monotonic() - start


def flags_of(case, code, rss, written):
    flags = []
    if code is None:
        flags.append("TIMEOUT")
    elif code < 0:
        flags.append("SIGNAL%d" % -code)
    elif code == 4:
        flags.append("EXIT4")
    elif code != 2 and not case.may_be_valid:
        flags.append("EXIT%d" % code)
    size = apparent_size(case.culprit)
    if size < SMALL_FILE and rss > SMALL_FILE_RSS_LIMIT:
        flags.append("RSS>1GB")
    if size >= SMALL_FILE and rss > max(2 * case.valid_need, SMALL_FILE_RSS_LIMIT):
        flags.append("RSS>2xNEED")
    if written and not case.may_be_valid:
        flags.append("WROTE:" + ",".join(written))
    return flags


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    here = os.path.dirname(os.path.abspath(__file__))
    parser.add_argument("--build", default=os.path.join(here, "..", "..", "build", "release"))
    parser.add_argument("--only", default="", help="run only cases whose name holds this")
    parser.add_argument("--fixtures", action="store_true",
                        help="also run the test fixtures left in the temporary directory")
    parser.add_argument("--keep", action="store_true", help="keep the corpus directory")
    args = parser.parse_args()
    binary = os.path.abspath(os.path.join(args.build, "refine-mesh"))
    phantom = os.path.abspath(os.path.join(args.build, "make-phantom"))
    root = tempfile.mkdtemp(prefix="malformed-memory-")
    try:
        valid_volume = os.path.join(root, "vol.nrrd")
        valid_mesh = os.path.join(root, "mesh.off")
        subprocess.run([phantom, "-o", valid_volume, "--mesh", valid_mesh], check=True,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        corpus = os.path.join(root, "corpus")
        os.makedirs(corpus)
        cases = malformed_corpus.build(corpus, os.path.join(here, "..", "fuzz", "regressions"))
        if args.fixtures:
            cases += malformed_corpus.fixtures(tempfile.gettempdir())
        cases = [c for c in cases if args.only in c.name]
        out_dir = os.path.join(root, "out")
        flagged = 0
        print("%-34s %11s %5s %8s %6s  %s" % ("case", "bytes", "exit", "rss_MB", "sec",
                                              "stderr (first line) / FLAGS"))
        for case in cases:
            os.makedirs(out_dir)
            volume = case.culprit if case.kind == "volume" else valid_volume
            mesh = case.culprit if case.kind == "mesh" else valid_mesh
            stderr_path = os.path.join(root, "stderr.txt")
            code, rss, secs = run_case(binary, volume, mesh, out_dir, stderr_path)
            written = sorted(os.listdir(out_dir))
            shutil.rmtree(out_dir)
            with open(stderr_path, "rb") as f:
                first = f.read(4096).decode("utf-8", "replace").split("\n")[0]
            first = first.replace(root + "/", "")
            flags = flags_of(case, code, rss, written)
            flagged += bool(flags)
            print("%-34s %11d %5s %8.1f %6.2f  %s%s" % (
                case.name[:34], apparent_size(case.culprit), "-" if code is None else code,
                rss / MB, secs, ("[" + " ".join(flags) + "] ") if flags else "", first[:110]),
                flush=True)
        print("%d cases, %d flagged" % (len(cases), flagged))
        return 1 if flagged else 0
    finally:
        if args.keep:
            print("corpus kept in " + root)
        else:
            shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
