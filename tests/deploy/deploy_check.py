# Guards deployment: the installed systemd units, the daemons' sd_notify protocol, and that every command line the docker files use is accepted by the binaries.
"""Deployment checks, one per ctest entry: deploy_check.py CHECK [options].

units     systemd-analyze verify on the units installed under --prefix prints nothing
notify    each daemon under a NOTIFY_SOCKET this script owns sends READY=1 and STATUS=,
          and WATCHDOG=1 exactly when WATCHDOG_USEC is set
lint      dockerfile-utils lint reports nothing on docker/Dockerfile
commands  every meshcast-* command line in docker-compose.yml and the Dockerfile's CMD
          (and the units' ExecStart with the example configs) passes --check, every flag kept
"""
import argparse
import json
import os
import re
import shlex
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time

import yaml

# Container (and unit) paths, mapped onto this build's files for --check.
MODELS_IN_IMAGE = "/opt/meshcast/share/meshcast/models"
STATE_IN_IMAGE = "/var/lib/meshcast"


def fail(message):
    print("FAIL: " + message)
    sys.exit(1)


def check_units(args):
    unit_dir = os.path.join(args.prefix, "lib/systemd/system")
    units = ["meshcast-server.service", "meshcast-client@.service"]
    with tempfile.TemporaryDirectory(prefix="meshcast-units-") as tmp:
        paths = []
        for unit in units:
            path = os.path.join(unit_dir, unit)
            if not os.path.isfile(path):
                fail(f"{path} is not installed")
            text = open(path).read()
            if "@MESHCAST_" in text:
                fail(f"{unit}: a placeholder was left unconfigured")
            starts = re.findall(r"^ExecStart=(\S+)", text, re.M)
            binary = os.path.join(args.prefix, "bin", unit.split("@")[0].split(".")[0])
            if starts != [binary]:
                fail(f"{unit}: ExecStart runs {starts}, not {binary} (the install prefix)")
            # A template is verified as an instance of it, beside it.
            name = unit.replace("@.", "@demo.")
            os.symlink(path, os.path.join(tmp, name))
            paths.append(os.path.join(tmp, name))
        run = subprocess.run(["systemd-analyze", "verify", *paths], capture_output=True, text=True)
        output = (run.stdout + run.stderr).strip()
        if run.returncode != 0 or output:
            fail(f"systemd-analyze verify exited {run.returncode}:\n{output}")
    print(f"units: {', '.join(units)} verify clean under {args.prefix}")


def thread_waits(pid):
    """Where each thread of a stuck process waits (kernel function and state), for the failure message."""
    waits = []
    for task in sorted(os.listdir(f"/proc/{pid}/task")):
        try:
            wchan = open(f"/proc/{pid}/task/{task}/wchan").read()
            state = open(f"/proc/{pid}/task/{task}/stat").read().rsplit(")", 1)[1].split()[0]
            waits.append(f"{task}:{wchan or '-'}({state})")
        except OSError:
            pass
    return ", ".join(waits)


def collect_notifications(argv, env, seconds, until, linger=0.0):
    """Runs argv with NOTIFY_SOCKET set until `until(messages)` holds (at most `seconds`),
    listens `linger` seconds more, then SIGTERMs it; returns the messages it sent."""
    with tempfile.TemporaryDirectory(prefix="meshcast-notify-") as tmp:
        path = os.path.join(tmp, "notify.sock")
        sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
        sock.bind(path)
        sock.settimeout(0.1)
        child_env = dict(os.environ, NOTIFY_SOCKET=path, **env)
        child_env.pop("WATCHDOG_PID", None)
        if "WATCHDOG_USEC" not in env:
            child_env.pop("WATCHDOG_USEC", None)
        log = open(os.path.join(tmp, "log"), "w+")
        proc = subprocess.Popen(argv, env=child_env, stdout=log, stderr=subprocess.STDOUT)
        messages = []
        deadline = time.monotonic() + seconds
        try:
            settled = None
            while time.monotonic() < deadline:
                if proc.poll() is not None:
                    break
                if settled is None and until(messages):
                    settled = time.monotonic()
                if settled is not None and time.monotonic() >= settled + linger:
                    break
                try:
                    messages += sock.recv(4096).decode().splitlines()
                except socket.timeout:
                    pass
            proc.send_signal(signal.SIGTERM)
            # Keep reading while it stops, so what it sends on the way out never meets a full
            # queue (libsystemd's sd_notify would block there; the daemons' own sender drops).
            stop_deadline = time.monotonic() + 20
            while proc.poll() is None and time.monotonic() < stop_deadline:
                try:
                    messages += sock.recv(4096).decode().splitlines()
                except socket.timeout:
                    pass
            if proc.poll() is None:
                log.seek(0)
                fail(f"{argv[0]} still runs 20 s after SIGTERM; it sent {messages}; its threads wait in "
                     f"{thread_waits(proc.pid)}; its log:\n{log.read()}")
            code = proc.wait()
            # What it sent on the way out (STOPPING=1) may still be in the socket's queue.
            sock.settimeout(0)
            try:
                while True:
                    messages += sock.recv(4096).decode().splitlines()
            except (BlockingIOError, socket.timeout):
                pass
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
            sock.close()
        log.seek(0)
        return messages, code, log.read()


def check_notify(args):
    binary = lambda name: os.path.join(args.bin, name)
    group = "239.255.94.11:5411"
    tmp = tempfile.mkdtemp(prefix="meshcast-notify-state-")
    try:
        runs = {
            "server": [binary("meshcast-server"), "--model", os.path.join(args.data, "fandisk.off"),
                       "--group", group, "--interface", "127.0.0.1", "--rate", "1M", "--log-level", "warn"],
            "client": [binary("meshcast-client"), "--group", group, "--interface", "127.0.0.1",
                       "--out", os.path.join(tmp, "snapshots"), "--status", os.path.join(tmp, "status.json"),
                       "--status-every", "100ms", "--log-level", "warn"],
        }
        needed = lambda watchdog: lambda m: (
            "READY=1" in m and any(x.startswith("STATUS=") for x in m) and (not watchdog or "WATCHDOG=1" in m))
        for name, argv in runs.items():
            for watchdog in (True, False):
                env = {"WATCHDOG_USEC": "1000000"} if watchdog else {}
                # Without a watchdog, listen two status intervals past READY and STATUS to see
                # that none is sent. Generous deadlines: a sanitizer build prepares slowly.
                messages, code, log = collect_notifications(argv, env, 30, needed(watchdog), 0 if watchdog else 2.5)
                what = f"{name} ({'with' if watchdog else 'without'} WATCHDOG_USEC)"
                if code != 0:
                    fail(f"{what} exited {code}:\n{log}")
                if not needed(watchdog)(messages):
                    fail(f"{what} sent {messages}, wanted READY=1, STATUS=...{' and WATCHDOG=1' if watchdog else ''}")
                if not watchdog and "WATCHDOG=1" in messages:
                    fail(f"{what} sent WATCHDOG=1 with no watchdog asked for")
                if "STOPPING=1" not in messages:
                    fail(f"{what} sent no STOPPING=1 on SIGTERM: {messages}")
                status = next(x for x in messages if x.startswith("STATUS="))
                print(f"notify: {what}: READY=1, {status!r}{', WATCHDOG=1' if watchdog else ''}, STOPPING=1")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def check_lint(args):
    linter = args.linter
    if not os.access(linter, os.X_OK):
        fail(f"{linter} is missing: scripts/setup installs it")
    dockerfile = os.path.join(args.source, "docker/Dockerfile")
    run = subprocess.run([linter, "lint", dockerfile], capture_output=True, text=True)
    output = (run.stdout + run.stderr).strip()
    if run.returncode != 0 or output:
        fail(f"dockerfile-utils lint exited {run.returncode}:\n{output}")
    print(f"lint: {dockerfile} is clean")


def compose_commands(source):
    """(name, argv, entrypoint) of each service in the resolved compose file."""
    compose = os.path.join(source, "docker/docker-compose.yml")
    run = subprocess.run(["docker-compose", "-f", compose, "config"], capture_output=True, text=True)
    if run.returncode != 0:
        fail(f"docker-compose config: {run.stderr.strip()}")
    services = yaml.safe_load(run.stdout)["services"]
    out = []
    for name, service in services.items():
        command = service.get("command") or []
        if isinstance(command, str):
            command = shlex.split(command)
        out.append((f"compose {name}", command, service.get("entrypoint")))
    return out


def dockerfile_commands(source):
    """The runtime stage's CMD, ENTRYPOINT and HEALTHCHECK CMD, in exec (JSON) form."""
    text = open(os.path.join(source, "docker/Dockerfile")).read().replace("\\\n", " ")
    out = []
    for keyword, rest in re.findall(r"^(CMD|ENTRYPOINT|HEALTHCHECK)\s+(.*)$", text, re.M):
        if keyword == "HEALTHCHECK":
            rest = rest.split("CMD", 1)[1].strip() if "CMD" in rest else "[]"
        if not rest.startswith("["):
            fail(f"Dockerfile {keyword} is not in exec form (JSON), so its flags cannot be checked: {rest}")
        out.append((f"Dockerfile {keyword}", json.loads(rest), None))
    return out


def unit_commands(source):
    """Each unit's ExecStart, with %i = demo and the example configs for /etc/meshcast."""
    out = []
    for unit in ("server/meshcast-server.service", "client/meshcast-client@.service"):
        text = open(os.path.join(source, unit)).read().replace("\\\n", " ")
        line = re.search(r"^ExecStart=(.*)$", text, re.M).group(1).replace("%i", "demo")
        argv = shlex.split(line.replace("@MESHCAST_BINDIR@/", ""))
        out.append((f"unit {os.path.basename(unit)}", argv, None))
    return out


def check_commands(args):
    tmp = tempfile.mkdtemp(prefix="meshcast-commands-")
    try:
        state = os.path.join(tmp, "state")
        srv = os.path.join(tmp, "srv")
        etc = os.path.join(tmp, "etc")
        for d in (state, os.path.join(state, "demo"), srv, etc):
            os.makedirs(d)
        # /srv/meshcast for the server's example config: fandisk prepared, elephant as a mesh.
        subprocess.run([os.path.join(args.bin, "meshcast-prep"), os.path.join(args.data, "fandisk.off"),
                        "-o", os.path.join(srv, "fandisk.mcs")], check=True, capture_output=True)
        os.symlink(os.path.join(args.data, "elephant.off"), os.path.join(srv, "elephant.off"))
        mapping = [(MODELS_IN_IMAGE, args.data), (STATE_IN_IMAGE, state), ("/srv/meshcast", srv),
                   ("/etc/meshcast", etc)]

        def mapped(text):
            for image_path, here in mapping:
                text = text.replace(image_path, here)
            return text

        examples = {"server.conf": "server/meshcast-server.conf.example",
                    "client-demo.conf": "client/meshcast-client.conf.example"}
        for name, example in examples.items():
            with open(os.path.join(etc, name), "w") as f:
                f.write(mapped(open(os.path.join(args.source, example)).read()))

        commands = compose_commands(args.source) + dockerfile_commands(args.source) + unit_commands(args.source)
        checked = 0
        for what, argv, entrypoint in commands:
            if entrypoint:
                check_entrypoint(what, entrypoint, args)
            if not argv or not argv[0].startswith("meshcast-"):
                fail(f"{what}: runs {argv[:1]}, not a meshcast tool")
            binary = os.path.join(args.bin, argv[0])
            run = subprocess.run([binary, *map(mapped, argv[1:]), "--check"], capture_output=True, text=True)
            lines = run.stdout.strip().splitlines()
            if run.returncode != 0 or len(lines) != 1 or "check passed" not in lines[0]:
                fail(f"{what}: {shlex.join(argv)} --check exited {run.returncode}:\n{run.stdout}{run.stderr}")
            print(f"commands: {what}: {lines[0]}")
            checked += 1
        check_loss_port(args.source)
        print(f"commands: {checked} command lines accepted")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def check_entrypoint(what, entrypoint, args):
    """The lossy client's entrypoint: its nft file is one the image installs, and nft takes it."""
    script = " ".join(entrypoint)
    for path in re.findall(r"nft -f (\S+)", script):
        name = os.path.basename(path)
        if path != f"/opt/meshcast/share/meshcast/{name}":
            fail(f"{what}: nft reads {path}, which the image does not install")
        local = os.path.join(args.source, "docker", name)
        if os.geteuid() == 0 and shutil.which("nft"):
            run = subprocess.run(["nft", "-c", "-f", local], capture_output=True, text=True)
            if run.returncode != 0:
                fail(f"{what}: nft -c -f {local}: {run.stderr.strip()}")
            print(f"commands: {what}: nft -c -f {local} passes")


def check_loss_port(source):
    """The loss rule's port is the demo group's."""
    rules = open(os.path.join(source, "docker/loss.nft")).read()
    ports = set(re.findall(r"udp dport (\d+)", rules))
    groups = set(re.findall(r"--group=\S+:(\d+)", open(os.path.join(source, "docker/docker-compose.yml")).read()))
    if not ports or ports != groups:
        fail(f"docker/loss.nft drops port {sorted(ports)}, the compose groups use {sorted(groups)}")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("check", choices=["units", "notify", "lint", "commands"])
    parser.add_argument("--source", required=True)
    parser.add_argument("--bin")
    parser.add_argument("--data")
    parser.add_argument("--prefix")
    parser.add_argument("--linter")
    args = parser.parse_args()
    {"units": check_units, "notify": check_notify, "lint": check_lint, "commands": check_commands}[args.check](args)


if __name__ == "__main__":
    main()
