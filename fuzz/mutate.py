#!/usr/bin/env python3
# Seeded mutants of a seed folder, for targets libFuzzer cannot run here (fuzz_checkpoint
# needs a clang build of the torch modules): bit flips, interesting bytes, cuts, copies,
# integer overwrites. Usage: fuzz/mutate.py SEEDS OUT COUNT SEED, then
# build/fuzz/fuzz_checkpoint OUT (runs every file; a crash names the file last printed).
import os, random, sys
seeds, out, n, seed = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
rng = random.Random(seed)
os.makedirs(out, exist_ok=True)
files = [os.path.join(seeds, f) for f in sorted(os.listdir(seeds))]
interesting = [0, 1, 0x7f, 0x80, 0xff, 0xfe]
for i in range(n):
    src = rng.choice(files)
    b = bytearray(open(src, 'rb').read())
    for _ in range(rng.randint(1, 8)):
        op = rng.randrange(6)
        if not b: break
        p = rng.randrange(len(b))
        if op == 0: b[p] ^= 1 << rng.randrange(8)
        elif op == 1: b[p] = rng.choice(interesting)
        elif op == 2: del b[p:p + rng.randint(1, 64)]
        elif op == 3: b[p:p] = b[p:p + rng.randint(1, 64)]
        elif op == 4: b = b[:p]
        elif op == 5:
            w = rng.choice([2, 4, 8]); v = rng.choice([0, 1, 2**31 - 1, 2**32 - 1, 2**63 - 1, 2**64 - 1, rng.getrandbits(w * 8)])
            b[p:p + w] = (v % (1 << (8 * w))).to_bytes(w, 'little')
    open(os.path.join(out, 'm%05d' % i), 'wb').write(bytes(b))
