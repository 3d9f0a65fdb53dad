#!/usr/bin/env python3
"""Depends of a cross-built (arm64) package, as dpkg-shlibdeps would compute them on an arm64
host: dpkg-shlibdeps itself asks the host's dpkg which package holds each library, and here the
arm64 libraries are not installed (the sysroot is unpacked .debs, glibc is the cross
toolchain's).

    shlibdeps_cross.py --objdump TOOL --debs DIR ELF...

For every library an ELF needs (NEEDED):
  glibc's (libc.so.6, libm.so.6, ld-linux-*.so.1, ...): libc6 (>= V), V the highest GLIBC_x.y
    symbol version the ELFs require of glibc (objdump -p "Version References"), as libc6's
    symbols file maps every symbol to the glibc release that added it;
  any other: the .deb in DIR (the sysroot's) that ships the library; V the highest version its
    symbols file gives for the symbols the ELFs import from it (objdump -T), else its shlibs.
Prints "dep, dep, ..." sorted; exit 1 if a library is found nowhere.
"""
import argparse
import os
import re
import subprocess
import sys

GLIBC = re.compile(r"^(libc|libm|libpthread|libdl|librt|libresolv|libutil|ld-linux[-a-z0-9_]*)"
                   r"\.so\.\d+$")


def run(*cmd):
    return subprocess.run(cmd, check=True, capture_output=True, text=True).stdout


def vkey(v):
    """Debian-ish version order for the upstream parts that matter here (2.34 < 2.74.6)."""
    return [int(x) if x.isdigit() else x for x in re.split(r"[.+~-]", v)]


def elf_info(objdump, path):
    """(NEEDED sonames, {soname: [GLIBC versions required]}, [imported symbol names])."""
    p = run(objdump, "-p", path)
    needed = re.findall(r"^\s+NEEDED\s+(\S+)", p, re.M)
    versions, cur = {}, None
    in_refs = False
    for line in p.splitlines():
        if line.startswith("Version References:"):
            in_refs = True
            continue
        if in_refs:
            m = re.match(r"\s+required from (\S+):", line)
            if m:
                cur = m.group(1)
                versions.setdefault(cur, [])
                continue
            m = re.match(r"\s+0x[0-9a-f]+ 0x[0-9a-f]+ \d+ (\S+)", line)
            if m and cur:
                versions[cur].append(m.group(1))
                continue
            if line.strip() == "" or not line.startswith(" "):
                in_refs = False
    t = run(objdump, "-T", path)
    imported = [l.split()[-1] for l in t.splitlines() if "*UND*" in l and l.split()]
    return needed, versions, imported


def deb_index(debs_dir):
    """{soname: deb path} of the shared libraries the .debs ship."""
    idx = {}
    for f in sorted(os.listdir(debs_dir)):
        if not f.endswith(".deb"):
            continue
        deb = os.path.join(debs_dir, f)
        for line in run("dpkg-deb", "-c", deb).splitlines():
            name = os.path.basename(line.split()[-1] if " -> " not in line
                                    else line.split(" -> ")[0].split()[-1])
            if re.match(r".+\.so\.\d+$", name):
                idx.setdefault(name, deb)
    return idx


def deb_min_version(deb, soname, symbols):
    """'pkg (>= v)' for soname from the deb's symbols file (the symbols used), else shlibs."""
    pkg = run("dpkg-deb", "-f", deb, "Package").strip()
    try:
        text = run("dpkg-deb", "--info", deb, "symbols")
    except subprocess.CalledProcessError:
        text = ""
    best, section = None, False
    for line in text.splitlines():
        if not line.startswith((" ", "|", "*", "#")):
            section = line.split()[0] == soname if line.split() else False
            continue
        if not section or not line.startswith(" "):
            continue
        m = re.match(r"\s+(\S+)@\S+\s+(\S+)", line)
        if m and m.group(1) in symbols:
            v = re.sub(r"-\d+$|~$", "", m.group(2))
            if best is None or vkey(v) > vkey(best):
                best = v
    if best:
        return f"{pkg} (>= {best})"
    shl = run("dpkg-deb", "--info", deb, "shlibs")
    stem, major = re.match(r"(.+)\.so\.(\d+)$", soname).groups()
    for line in shl.splitlines():
        f = line.split(None, 2)
        if len(f) == 3 and f[0] == stem and f[1] == major:
            return f[2].strip()
    return pkg


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--objdump", required=True)
    ap.add_argument("--debs", required=True)
    ap.add_argument("elf", nargs="+")
    a = ap.parse_args()
    needed, glibc_versions, imported = set(), [], set()
    for path in a.elf:
        n, vers, imp = elf_info(a.objdump, path)
        needed.update(n)
        imported.update(imp)
        for so, vs in vers.items():
            if GLIBC.match(so):
                glibc_versions += [v[len("GLIBC_"):] for v in vs if v.startswith("GLIBC_")]
    idx = deb_index(a.debs)
    deps, missing = set(), []
    for so in sorted(needed):
        if GLIBC.match(so):
            v = max(glibc_versions, key=vkey) if glibc_versions else None
            deps.add(f"libc6 (>= {v})" if v else "libc6")
        elif so in idx:
            deps.add(deb_min_version(idx[so], so, imported))
        else:
            missing.append(so)
    if missing:
        print(f"shlibdeps_cross: no package in {a.debs} ships {', '.join(missing)}",
              file=sys.stderr)
        return 1
    print(", ".join(sorted(deps)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
