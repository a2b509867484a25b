#!/usr/bin/env bash
# What of docker/ can be checked without a Docker engine (none runs on the development
# machines): every file the Dockerfile COPYs exists, the entrypoint and scripts parse,
# compose.yaml is valid YAML with the expected services, and the interface package has
# what colcon needs. Run from CI: bash docker/check.sh
set -euo pipefail
cd "$(dirname "$0")/.."
fail=0
while read -r src; do
    for s in $src; do
        [ -e "$s" ] || { echo "docker/check: COPY source $s missing" >&2; fail=1; }
    done
done < <(grep -E '^COPY ' docker/Dockerfile | grep -v -- '--from=' | sed -E 's/^COPY +//; s/ +[^ ]+$//')
bash -n docker/entrypoint.sh
python3 - <<'PY'
import sys, xml.etree.ElementTree as ET
try:
    import yaml
except ImportError:
    yaml = None
if yaml:
    c = yaml.safe_load(open("docker/compose.yaml"))
    assert set(c["services"]) == {"cell", "shell"}, c["services"].keys()
root = ET.parse("msgs/uv_print_msgs/package.xml").getroot()
assert root.findtext("name") == "uv_print_msgs"
assert root.findtext("member_of_group") == "rosidl_interface_packages"
cm = open("msgs/uv_print_msgs/CMakeLists.txt").read()
assert "rosidl_generate_interfaces" in cm
print("docker/check: ok" + ("" if yaml else " (PyYAML missing: compose.yaml not parsed)"))
PY
exit $fail
