#!/usr/bin/env python3
"""Offline checks of the files airec installs into the system, for what systemd 252 (Debian 12) cannot check
itself: udev rules (`udevadm verify` only exists from systemd 253) and systemd-networkd .network files (no
verify command at all).

  check_system_files.py udev FILE...            syntax and meaning of udev rules
  check_system_files.py network NETWORKD FILE   keys known to that systemd-networkd binary, and airec's bus

Prints one line per problem as FILE:LINE: message and exits 1 if there was any.
"""
import grp
import re
import sys

problems = []
checked = []


def problem(path, line, message):
    problems.append(f"{path}:{line}: {message}")


# ---- udev rules (udev(7)).
# Keys that only match, keys that only assign, keys that do both; those with an {attribute}.
MATCH_ONLY = {"ACTION", "DEVPATH", "KERNEL", "KERNELS", "SUBSYSTEM", "SUBSYSTEMS", "DRIVER", "DRIVERS",
              "ATTRS", "TEST", "PROGRAM", "RESULT", "CONST", "TAGS", "SYSCTL"}
ASSIGN_ONLY = {"OWNER", "GROUP", "MODE", "SECLABEL", "RUN", "LABEL", "GOTO", "IMPORT", "OPTIONS"}
BOTH = {"NAME", "SYMLINK", "ATTR", "ENV", "TAG", "SYSCTL"}
WITH_ATTRIBUTE = {"ATTR", "ATTRS", "ENV", "TEST", "SYSCTL", "CONST", "SECLABEL", "RUN", "IMPORT"}
NEEDS_ATTRIBUTE = {"ATTR", "ATTRS", "ENV", "SYSCTL", "CONST", "SECLABEL"}
MATCH_OPS = {"==", "!="}
ASSIGN_OPS = {"=", "+=", "-=", ":="}
TOKEN = re.compile(r'\s*(?P<key>[A-Z_]+)(?:\{(?P<attr>[^}]*)\})?\s*(?P<op>==|!=|\+=|-=|:=|=)\s*'
                   r'"(?P<value>(?:[^"\\]|\\.)*)"\s*(?P<sep>,|$|)')
# udev(7) substitutions: $name forms and their %x short forms.
SUBSTITUTION = re.compile(r'\$(?:\$|attr\{[^}]+\}|env\{[^}]+\}|sysfs\{[^}]+\}|kernel|number|devpath|id|'
                          r'driver|name|links|root|sys|devnode|major|minor|result)|%(?:%|[knpbMmcPNrSs]|'
                          r'[sEc]\{[^}]+\})|\$|%')


def check_value_substitutions(path, n, key, value):
    for m in SUBSTITUTION.finditer(value):
        if m.group(0) in ("$", "%"):
            problem(path, n, f"{key}: unknown substitution at '{value[m.start():m.start() + 12]}'")


def check_udev_rule(path, n, text):
    pos, matches, assigns = 0, 0, 0
    tokens = []
    while pos < len(text):
        m = TOKEN.match(text, pos)
        if not m:
            problem(path, n, f"cannot parse at '{text[pos:pos + 30].strip()}' (KEY==\"value\" or KEY=\"value\", "
                             "comma-separated)")
            return
        tokens.append(m)
        pos = m.end()
        if m.group("sep") == "" and pos < len(text):
            problem(path, n, "missing comma between keys")
            return
    for m in tokens:
        key, attr, op, value = m.group("key"), m.group("attr"), m.group("op"), m.group("value")
        if key not in MATCH_ONLY | ASSIGN_ONLY | BOTH:
            problem(path, n, f"unknown key {key}")
            continue
        if attr is not None and key not in WITH_ATTRIBUTE:
            problem(path, n, f"{key} takes no {{attribute}}")
        if attr is None and key in NEEDS_ATTRIBUTE:
            problem(path, n, f"{key} needs an {{attribute}}")
        if op in MATCH_OPS:
            if key in ASSIGN_ONLY:
                problem(path, n, f"{key} cannot be matched ({op})")
            matches += 1
        else:
            if key in MATCH_ONLY and not (key == "SYSCTL"):
                problem(path, n, f"{key} cannot be assigned ({op}); did you mean ==?")
            assigns += 1
            if key == "MODE" and not re.fullmatch(r"0?[0-7]{3}", value):
                problem(path, n, f"MODE \"{value}\" is not an octal mode such as 0660")
            if key == "GROUP" and "$" not in value and "%" not in value:
                try:
                    grp.getgrnam(value)
                except KeyError:
                    problem(path, n, f"GROUP \"{value}\" does not exist on this system")
            if key == "SYMLINK" and value.startswith("/"):
                problem(path, n, "SYMLINK is relative to /dev, without a leading /")
            if key == "NAME" and "$" not in value and "%" not in value:
                if len(value) > 15:
                    problem(path, n, f"NAME \"{value}\": a network interface name has at most 15 characters")
                if not re.fullmatch(r"[A-Za-z0-9_.-]+", value):
                    problem(path, n, f"NAME \"{value}\" has characters an interface name cannot")
        check_value_substitutions(path, n, key, value)
    if matches == 0:
        problem(path, n, "rule has no match key: it would apply to every device")
    if assigns == 0:
        problem(path, n, "rule assigns nothing")
    # Writing sysfs attributes or renaming on every event (change, remove) is a mistake: only on add.
    writes = [m for m in tokens if m.group("op") in ASSIGN_OPS and m.group("key") in ("ATTR", "NAME")]
    has_add = any(m.group("key") == "ACTION" and m.group("op") == "==" and m.group("value") == "add" for m in tokens)
    if writes and not has_add:
        problem(path, n, "ATTR/NAME assignments without ACTION==\"add\" run on every event")
    if any(m.group("key") == "NAME" and m.group("op") in ASSIGN_OPS for m in tokens) and not any(
            m.group("key") == "SUBSYSTEM" and m.group("value") == "net" for m in tokens):
        problem(path, n, "NAME only renames network interfaces: match SUBSYSTEM==\"net\"")


def check_udev(paths):
    for path in paths:
        with open(path, encoding="utf-8") as f:
            lines = f.read().split("\n")
        rules = 0
        n = 0
        while n < len(lines):
            start, text = n + 1, lines[n]
            while text.endswith("\\") and n + 1 < len(lines):
                n += 1
                text = text[:-1] + lines[n]
            n += 1
            if text.strip() == "" or text.lstrip().startswith("#"):
                continue
            rules += 1
            check_udev_rule(path, start, text.strip())
        if rules == 0:
            problem(path, 0, "no rules")
        checked.append(f"{path}: {rules} rules")


# ---- systemd-networkd .network files.
def networkd_keys(binary):
    # The binary's gperf table holds every Section.Key it parses; it is the authority for this systemd.
    with open(binary, "rb") as f:
        data = f.read()
    keys = {k.decode() for k in re.findall(rb"(?<![A-Za-z0-9.])([A-Z][A-Za-z0-9]+\.[A-Z][A-Za-z0-9]+)\x00", data)}
    if "CAN.BitRate" not in keys or "Match.Name" not in keys:
        raise SystemExit(f"{binary}: no [CAN]/[Match] key table found; is it systemd-networkd?")
    return keys


def bitrate(value):
    m = re.fullmatch(r"(\d+(?:\.\d+)?)([KMG]?)", value)
    if not m:
        return None
    return float(m.group(1)) * {"": 1, "K": 1e3, "M": 1e6, "G": 1e9}[m.group(2)]


def check_network(binary, path):
    known = networkd_keys(binary)
    values, section = {}, None
    with open(path, encoding="utf-8") as f:
        for n, line in enumerate(f, 1):
            s = line.strip()
            if s == "" or s[0] in "#;":
                continue
            if s.startswith("["):
                if not re.fullmatch(r"\[[A-Za-z]+\]", s):
                    problem(path, n, f"bad section header {s}")
                section = s[1:-1]
                continue
            if "=" not in s:
                problem(path, n, "expected Key=value")
                continue
            if section is None:
                problem(path, n, "key before any [Section]")
                continue
            key, value = (p.strip() for p in s.split("=", 1))
            if f"{section}.{key}" not in known:
                problem(path, n, f"[{section}] {key}= is not a key this systemd-networkd knows")
            values[f"{section}.{key}"] = (n, value)
    checked.append(f"{path}: {len(values)} keys, all known to {binary}")
    # What the airec buses need (docs/protocol.md): CAN FD at 1 Mbit/s nominal and 5 Mbit/s data, restarting
    # after bus-off, on every can* interface.
    def need(key, test, why):
        if key not in values:
            problem(path, 0, f"{key} missing: {why}")
        elif not test(values[key][1]):
            problem(path, values[key][0], f"{key}={values[key][1]}: {why}")
    need("Match.Name", lambda v: "can*" in v.split(), "must match can* interfaces")
    need("CAN.BitRate", lambda v: bitrate(v) == 1e6, "the nominal rate is 1 Mbit/s")
    need("CAN.DataBitRate", lambda v: bitrate(v) == 5e6, "the data rate is 5 Mbit/s")
    need("CAN.FDMode", lambda v: v in ("yes", "true", "1", "on"), "the buses run CAN FD")
    need("CAN.RestartSec", lambda v: re.fullmatch(r"\d+(ms|s)?", v) is not None and not re.fullmatch(r"0+(ms|s)?", v),
         "a non-zero time span: restart after bus-off")
    for key in ("CAN.SamplePoint", "CAN.DataSamplePoint"):
        if key in values and not re.fullmatch(r"\d+(\.\d+)?%", values[key][1]):
            problem(path, values[key][0], f"{key} is a percentage")


def main(argv):
    if len(argv) >= 3 and argv[1] == "udev":
        check_udev(argv[2:])
    elif len(argv) == 4 and argv[1] == "network":
        check_network(argv[2], argv[3])
    else:
        print(__doc__)
        return 2
    for p in problems:
        print(p)
    if not problems:
        for c in checked:
            print(f"ok: {c}")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
