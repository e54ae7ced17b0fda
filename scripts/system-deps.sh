#!/usr/bin/env bash
# System packages the build and the tests need beyond Rust and Python: the OpenSSL headers and
# pkg-config, which the ROS 2 bridge's DDS Security links (RustDDS's `security` feature, through
# openssl-sys), and the `openssl` command the SROS2 keystore recipe in docs/robots.md runs
# (tests/ros2_security.rs), and Slurm with MUNGE, which the Slurm engine of `imp sweep` is
# tested against (tests/sweep_slurm.rs starts a one-node cluster), and nftables, whose rules
# drop packets in the network-fault tests (tests/ros2_faults.rs). Installs them with apt-get
# (Debian, Ubuntu) only when missing.
set -euo pipefail
missing=()
if ! command -v pkg-config >/dev/null 2>&1; then
    missing+=(pkg-config libssl-dev)
elif ! pkg-config --exists openssl; then
    missing+=(libssl-dev)
fi
command -v openssl >/dev/null 2>&1 || missing+=(openssl)
has_sbin() { command -v "$1" >/dev/null 2>&1 || [ -x "/usr/sbin/$1" ]; }
{ has_sbin slurmctld && has_sbin slurmd && command -v sbatch >/dev/null 2>&1; } || missing+=(slurm-wlm)
has_sbin munged || missing+=(munge)
has_sbin nft || missing+=(nftables)
[ ${#missing[@]} -eq 0 ] && exit 0
if ! command -v apt-get >/dev/null 2>&1; then
    echo "system-deps: install ${missing[*]} (the OpenSSL development files, pkg-config, openssl, Slurm, MUNGE, nftables) with your package manager" >&2
    exit 1
fi
sudo=""
[ "$(id -u)" -ne 0 ] && sudo="sudo"
echo "system-deps: installing ${missing[*]}" >&2
$sudo apt-get update -qq
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
