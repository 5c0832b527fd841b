"""Real services on localhost for the scale-out tests, started by the tests themselves: moto's
S3-compatible server (with IAM checks, so wrong credentials are refused) and a throwaway
PostgreSQL cluster (Debian's server, `initdb` + `pg_ctl` in a temporary folder, as the
unprivileged `postgres` user when the tests run as root). A service that cannot start skips its
tests with one line saying why."""

from __future__ import annotations

import glob
import os
import pwd
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

#: moto serves these many requests before it checks credentials: the three that make the test user
UNAUTHENTICATED_SETUP_REQUESTS = 3


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def wait_for_port(port: int, process: subprocess.Popen, seconds: float) -> bool:
    """Whether `port` on localhost accepts a connection within `seconds` while `process` lives."""
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline and process.poll() is None:
        with socket.socket() as probe:
            if probe.connect_ex(("127.0.0.1", port)) == 0:
                return True
        time.sleep(0.1)
    return False


@pytest.fixture(scope="session")
def s3_server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[dict[str, str]]:
    """moto's S3 server on a free port; yields the environment (endpoint, a test user's keys)
    that s3fs, the Kedro runs and the Dask workers read."""
    import boto3

    log = tmp_path_factory.mktemp("moto") / "server.log"
    port = free_port()
    with log.open("w") as out:
        env = {**os.environ, "INITIAL_NO_AUTH_ACTION_COUNT": str(UNAUTHENTICATED_SETUP_REQUESTS)}
        process = subprocess.Popen([sys.executable, "-m", "moto.server", "-H", "127.0.0.1", "-p", str(port)],
                                   stdout=out, stderr=subprocess.STDOUT, env=env)
    try:
        if not wait_for_port(port, process, 30):
            pytest.skip(f"moto's S3 server did not start on port {port} (see {log})")
        endpoint = f"http://127.0.0.1:{port}"
        iam = boto3.client("iam", endpoint_url=endpoint, region_name="us-east-1", aws_access_key_id="setup",
                           aws_secret_access_key="setup")
        iam.create_user(UserName="ci")
        iam.put_user_policy(UserName="ci", PolicyName="s3", PolicyDocument=(
            '{"Version": "2012-10-17", "Statement": [{"Effect": "Allow", "Action": "s3:*", "Resource": "*"}]}'))
        key = iam.create_access_key(UserName="ci")["AccessKey"]
        yield {"AWS_ENDPOINT_URL": endpoint, "AWS_DEFAULT_REGION": "us-east-1",
               "AWS_ACCESS_KEY_ID": key["AccessKeyId"], "AWS_SECRET_ACCESS_KEY": key["SecretAccessKey"]}
    finally:
        process.terminate()
        process.wait(timeout=30)


@pytest.fixture
def s3(s3_server: dict[str, str], monkeypatch: pytest.MonkeyPatch) -> dict[str, str]:
    """The S3 server's environment set for this test (and the processes it starts)."""
    for name, value in s3_server.items():
        monkeypatch.setenv(name, value)
    return s3_server


def _postgres_bin() -> Path | None:
    found = sorted(glob.glob("/usr/lib/postgresql/*/bin/initdb"), key=lambda p: int(Path(p).parts[4]))
    return Path(found[-1]).parent if found else None


@pytest.fixture(scope="session")
def postgres() -> Iterator[str]:
    """A throwaway PostgreSQL on a free port with a database `hpo`; yields its SQLAlchemy URL."""
    binaries = _postgres_bin()
    if binaries is None:
        pytest.skip("no PostgreSQL server here (Debian's package postgresql: make test installs it)")
    as_user: list[str] = []
    folder = Path(tempfile.mkdtemp(prefix="depth_denoise_pg_"))
    if os.geteuid() == 0:  # initdb refuses to run as root
        try:
            user = pwd.getpwnam("postgres")
        except KeyError:
            pytest.skip("running as root, and no unprivileged postgres user to run PostgreSQL as")
        os.chown(folder, user.pw_uid, user.pw_gid)
        as_user = ["runuser", "-u", "postgres", "--"]
    port, data = free_port(), folder / "data"

    def pg(*command: str) -> subprocess.CompletedProcess:
        return subprocess.run([*as_user, *command], capture_output=True, text=True, timeout=120)

    try:
        steps = [pg(str(binaries / "initdb"), "-D", str(data), "-U", "ci", "--auth=trust", "-E", "UTF8")]
        steps.append(pg(str(binaries / "pg_ctl"), "-D", str(data), "-l", str(folder / "server.log"), "-w", "-o",
                        f"-p {port} -k {folder} -c listen_addresses=127.0.0.1", "start"))
        steps.append(pg(str(binaries / "createdb"), "-h", "127.0.0.1", "-p", str(port), "-U", "ci", "hpo"))
        failed = next((step for step in steps if step.returncode != 0), None)
        if failed is not None:
            pytest.skip(f"PostgreSQL did not start: {' '.join(failed.args[len(as_user):][:1])} said "
                        f"{(failed.stderr or failed.stdout).strip().splitlines()[-1:]}")
        yield f"postgresql+psycopg://ci@127.0.0.1:{port}/hpo"
    finally:
        pg(str(binaries / "pg_ctl"), "-D", str(data), "-m", "fast", "-w", "stop")
        shutil.rmtree(folder, ignore_errors=True)
