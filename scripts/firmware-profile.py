#!/usr/bin/env python3
"""Executed instructions per function between two calls of a marker.

Reads QEMU's `-d in_asm,exec,nochain` log: each translated block is listed
once ("IN:" then one line per guest instruction), and every execution of a
block is a "Trace" line naming its guest address. Between the first and
the second execution of the marker's block, each executed block adds its
instruction count to the function holding its address (from `llvm-nm -n`).
"""
import bisect
import collections
import subprocess
import sys


def main():
    if len(sys.argv) != 5:
        sys.exit("usage: firmware-profile.py QEMU_LOG ELF LLVM_NM MARK_SYMBOL")
    log, elf, nm, mark_symbol = sys.argv[1:]
    symbols = []
    mark = None
    listing = subprocess.run([nm, "-C", "-n", elf], capture_output=True, text=True, check=True)
    for line in listing.stdout.splitlines():
        parts = line.split(" ", 2)
        if len(parts) == 3 and parts[1] in "tT":
            address = int(parts[0], 16)
            symbols.append((address, parts[2]))
            if parts[2] == mark_symbol:
                mark = address
    if mark is None:
        sys.exit(f"{elf} has no function {mark_symbol}")
    addresses = [address for address, _ in symbols]
    block_len = {}
    executions = collections.Counter()
    start, length, window = None, 0, None
    with open(log, errors="replace") as lines:
        for line in lines:
            if line.startswith("IN:"):
                start, length = None, 0
            elif line.startswith("0x") and line[10:11] == ":":
                address = int(line[:10], 16)
                start = address if start is None else start
                length += 1
            elif line.startswith("Trace"):
                if start is not None:
                    block_len[start] = length
                    start = None
                address = int(line.split("[", 1)[1].split("/")[1], 16)
                if address == mark:
                    window = window is None
                    if window is False:
                        break
                elif window:
                    executions[address] += 1
            elif start is not None and not line.strip() or line.startswith("----"):
                if start is not None:
                    block_len[start] = length
                start = None
    if window is not False:
        sys.exit("the log does not hold both marks")
    per_function = collections.Counter()
    for address, count in executions.items():
        if address not in block_len:
            sys.exit(f"block {address:#x} executed but never listed")
        index = bisect.bisect_right(addresses, address & ~1) - 1
        name = symbols[index][1] if index >= 0 else "?"
        per_function[name.rsplit("::h", 1)[0]] += block_len[address] * count
    total = sum(per_function.values())
    print(f"| function | instructions | share |")
    print(f"|---|---:|---:|")
    for name, count in per_function.most_common(15):
        print(f"| `{name}` | {count:,} | {100 * count / total:.1f} % |")
    print(f"| all, between the marks | {total:,} | 100 % |")


if __name__ == "__main__":
    main()
