"""Overwrites frames of an MJPG AVI with bytes that are no JPEG, keeping their sizes (the frames
then fail to decode): corrupt_avi.py IN.avi OUT.avi K [K ...] (frame indices from 0, in the
order of the AVI index, 'idx1'). As tests/test_stream.cpp's Avi::corrupt()."""

import struct
import sys


def main():
    src, dst, ks = sys.argv[1], sys.argv[2], [int(k) for k in sys.argv[3:]]
    data = bytearray(open(src, "rb").read())
    movi, idx1 = data.find(b"movi"), data.rfind(b"idx1")
    (size,) = struct.unpack_from("<I", data, idx1 + 4)
    frames = []
    for e in range(size // 16):
        entry = idx1 + 8 + 16 * e
        if data[entry:entry + 4] != b"00dc":
            continue
        offset, length = struct.unpack_from("<II", data, entry + 8)
        frames.append((movi + offset + 8, length))  # offsets from the 'movi' list's type
    for k in ks:
        start, length = frames[k]
        data[start:start + length] = b"\x55" * length
    open(dst, "wb").write(data)
    print(f"{len(ks)} of {len(frames)} frames corrupted -> {dst}")


if __name__ == "__main__":
    main()
