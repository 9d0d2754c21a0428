#!/usr/bin/env python3
"""Writes the hand-made hostile inputs of tests/hostile/inputs/ (committed;
rerun only to change them). Each file is one attack the readers once fell to
(issue 32); tests/hostile/test_hostile_inputs.cpp says what each must give.
Needs the zstd and lz4 command-line tools for the compressed chunks."""
import pathlib
import struct
import subprocess
import zlib

OUT = pathlib.Path(__file__).resolve().parent / "inputs"
MAGIC = b"\x89MCAP0\r\n"
WRAP = 2**64 - 8  # an offset that, plus any length of 8 or more, wraps past 2^64


def u8(v): return struct.pack("<B", v)
def u16(v): return struct.pack("<H", v)
def u32(v): return struct.pack("<I", v)
def u64(v): return struct.pack("<Q", v % 2**64)
def s(text): return u32(len(text)) + text.encode()
def record(op, body): return u8(op) + u64(len(body)) + body


def message(seq):
    return record(0x05, u16(1) + u32(seq) + u64(seq * 1000) + u64(seq * 1000) + b'{"seq":%d}' % seq)


def schema_and_channel():
    return (record(0x03, u16(1) + s("hostile") + s("jsonschema") + s("{}")) +
            record(0x04, u16(1) + u16(1) + s("/hostile") + s("json") + u32(0)))


def pack(codec, raw):
    if codec == "":
        return raw
    tool = {"zstd": ["zstd", "-q", "-c"], "lz4": ["lz4", "-q", "-c", "--content-size"]}[codec]
    return subprocess.run(tool, input=raw, capture_output=True, check=True).stdout


def chunk(codec, first_seq, claimed_size=None):
    raw = b"".join(message(first_seq + k) for k in range(3))
    size = len(raw) if claimed_size is None else claimed_size
    body = (u64(first_seq * 1000) + u64((first_seq + 2) * 1000) + u64(size) + u32(zlib.crc32(raw)) + s(codec) +
            u64(len(pack(codec, raw))) + pack(codec, raw))
    return record(0x06, body), len(raw), len(pack(codec, raw))


def chunk_index(start, offset, length, codec="", compressed=0, uncompressed=0):
    return record(0x08, u64(start) + u64(start + 2000) + u64(offset) + u64(length) + u32(0) + u64(0) + s(codec) +
                  u64(compressed) + u64(uncompressed))


def mcap(data_records, summary_records, crc=True):
    data = MAGIC + record(0x01, s("") + s("make_inputs.py")) + data_records + record(0x0F, u32(0))
    summary_start = len(data)
    footer_head = u8(0x02) + u64(20) + u64(summary_start) + u64(0)
    covered = summary_records + footer_head
    return data + summary_records + footer_head + u32(zlib.crc32(covered) if crc else 0) + MAGIC


def write(name, content):
    (OUT / name).write_bytes(content if isinstance(content, bytes) else content.encode())


def mcap_inputs():
    head = schema_and_channel()
    for crc in (True, False):
        tag = "" if crc else "_crc0"
        write(f"mcap_chunk_index_wrap{tag}.mcap", mcap(head, head + chunk_index(0, WRAP, 16), crc))
        meta_index = record(0x0D, u64(WRAP) + u64(20) + s("tslam.recorder"))
        write(f"mcap_metadata_index_wrap{tag}.mcap", mcap(head, head + meta_index, crc))
    # A good chunk, one whose header claims 12 GiB, another good one.
    for codec in ("zstd", "lz4", ""):
        good1, _, _ = chunk(codec, 0)
        bomb, _, _ = chunk(codec, 10, claimed_size=12 << 30)
        good2, _, _ = chunk(codec, 20)
        data_start = len(MAGIC) + len(record(0x01, s("") + s("make_inputs.py"))) + len(head)
        at_bomb = data_start + len(good1)
        index = chunk_index(10000, at_bomb, len(bomb), codec, len(bomb), 12 << 30)
        write(f"mcap_chunk_size_bomb_{codec or 'none'}.mcap", mcap(head + good1 + bomb + good2, head + index))


def cloud_inputs():
    pcd = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\n"
    write("pcd_count_zero_ascii.pcd", pcd + "COUNT 1 1 0\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2\n")
    write("pcd_count_zero_binary.pcd", pcd + "COUNT 0 0 0\nWIDTH 1\nHEIGHT 1\nPOINTS 1000000000\nDATA binary\n1234")
    # 1537228672809129302 * 12 bytes wraps 2^64 to 8: the old check passed.
    write("pcd_points_product_wrap.pcd", pcd + "COUNT 1 1 1\nPOINTS 1537228672809129302\nDATA binary\n" + "\0" * 12)
    write("pcd_count_product_wrap.pcd", pcd + "COUNT 1 1 4611686018427387904\nPOINTS 1\nDATA binary\n" + "\0" * 12)
    write("pcd_points_bomb.pcd", pcd + "COUNT 1 1 1\nWIDTH 100000000\nHEIGHT 1\nPOINTS 100000000\nDATA ascii\n1 2 3\n")
    write("pcd_points_not_integer.pcd", pcd + "POINTS 1e30\nDATA binary\n")
    # DATA binary_compressed: uint32 compressed size, uint32 uncompressed size, LZF data.
    def compressed(points, sizes, lzf):
        head = pcd + "COUNT 1 1 1\nWIDTH %d\nHEIGHT 1\nPOINTS %d\nDATA binary_compressed\n" % (points, points)
        return head.encode() + u32(sizes[0]) + u32(sizes[1]) + lzf
    one_point = b"\x0b" + b"\0" * 12  # 12 literal bytes
    write("pcd_compressed_points_bomb.pcd", compressed(10**12, (13, 12), one_point))
    write("pcd_compressed_expansion_bomb.pcd", compressed(10**8, (4, 12 * 10**8), b"\x00\x01\xe0\xff"))
    write("pcd_compressed_copy_before_start.pcd", compressed(1, (4, 12), b"\x00\x01\x20\x05"))
    write("pcd_compressed_truncated.pcd", compressed(1, (13, 12), one_point[:7]))
    ply = "ply\nformat binary_little_endian 1.0\nelement vertex %s\nproperty float x\nproperty float y\n" \
          "property float z\nend_header\n"
    write("ply_vertex_product_wrap.ply", ply % "1537228672809129302" + "\0" * 12)
    write("ply_vertex_not_integer.ply", ply % "1e30" + "\0" * 12)
    write("ply_vertex_bomb.ply", (ply % "100000000").replace("binary_little_endian", "ascii") + "1 2 3\n")


def text_inputs():
    # fuzz_carmen: a ten-digit ipc_timestamp, 9762052857 s, overflowed int64
    # nanoseconds (UBSan) and was kept as a wrapped stamp. The largest that
    # fits, 9223372036.854775807 s, is still read.
    odom = "ODOM 0.000000 0.000000 -0.002458 0.000000 0.000000 0.000000 %s nohost 0.000000\n"
    write("carmen_stamp_overflow.clf", odom % "976052857.337284" + odom % "9762052857.0" +
          odom % "9223372036.854775807" + odom % "9223372037.0")
    # fuzz_carmen: retiming summed the stamps (ns) in an int64: 2 x 9e18 overflowed.
    write("carmen_retime_overflow.clf", odom % "0.0" + odom % "9000000000.0" + odom % "9000000000.0")
    # fuzz_tum, fuzz_relations: the same stamps through the evaluation's
    # readers; twenty digits went through llround of 9.3e19 ns (undefined).
    write("tum_stamp_overflow.tum", "1305031102.175304 0 0 0 0 0 0 1\n9305031102.475304 0.5 0.3 0 0 0 0 1\n")
    write("relations_stamp_overflow.txt", "93050311020000000000.5 93050311020000000001.5 0.5 0.1 0 0 0 0.01\n")


if __name__ == "__main__":
    OUT.mkdir(exist_ok=True)
    mcap_inputs()
    cloud_inputs()
    text_inputs()
