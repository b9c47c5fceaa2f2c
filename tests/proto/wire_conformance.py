# Guards proto/PROTOCOL.md: a decoder written from it alone checks its rules on what the server sends and prep writes.
"""Wire conformance: wire_conformance.py --bin DIR --data DIR

An independent decoder of meshcast's wire format, written from proto/PROTOCOL.md and nothing
else (no C++ source): it must not share a bug with proto/. It makes a .mcs of fandisk.off with
meshcast-prep and a key pair with meshcast-keygen, then captures two cycles of meshcast-server
on loopback multicast in a few settings and checks the document's rules on each: the
frame (§1), positions (§2), ANNOUNCE (§3), BASE and the base blob (§4), VERTICES (§5), the
cycle (§6), the .mcs file against the wire (§7) and the signature trailer (§10).

A failure is one line naming the section and the rule. Exit 0: conforms; 1: a violation (or
datagrams the kernel lost twice in a row, which is said as such).
"""
import argparse
import array
import collections
import ctypes
import ctypes.util
import math
import os
import socket
import struct
import subprocess
import sys
import tempfile
import time
from fractions import Fraction

MAGIC = 0x5453434D
ANNOUNCE, BASE, VERTICES = 1, 2, 3
HEADER, CRC, SIGNATURE = 24, 4, 64
IPV4_UDP_HEADERS = 28
# bit/s: two cycles take well under a second; the receive buffer holds both, so a slow reader loses nothing.
RATE = 20_000_000


class Violation(Exception):
    def __init__(self, section, rule, detail=""):
        super().__init__(f"PROTOCOL.md {section}: {rule}" + (f" ({detail})" if detail else ""))


class Lost(Exception):
    """Datagrams missing from a capture: loopback loss on a loaded host, or a server that skips some."""


def require(ok, section, rule, detail=""):
    if not ok:
        raise Violation(section, rule, detail)


def ceil_div(a, b):
    return -(-a // b)


# Preamble: the Castagnoli CRC, reflected, initial value and final xor 0xFFFFFFFF.
CRC_TABLE = []
for byte in range(256):
    for _ in range(8):
        byte = (byte >> 1) ^ 0x82F63B78 if byte & 1 else byte >> 1
    CRC_TABLE.append(byte)


def crc32c(data):
    crc = 0xFFFFFFFF
    for b in data:
        crc = CRC_TABLE[(crc ^ b) & 0xFF] ^ (crc >> 8)
    return crc ^ 0xFFFFFFFF


def unpack_bits(data, bits, count, section, what):
    """Preamble: `count` fields of `bits` bits, least significant bit first, zero-padded to a byte."""
    require(len(data) == ceil_div(bits * count, 8), section, f"{what} take ⌈{count}·{bits}/8⌉ bytes", len(data))
    value = int.from_bytes(data, "little")
    require(value >> (bits * count) == 0, section, f"{what}: padding bits are zero")
    mask = (1 << bits) - 1
    return [(value >> (bits * i)) & mask for i in range(count)]


def triples(values):
    return [tuple(values[i:i + 3]) for i in range(0, len(values), 3)]


class Sodium:
    """Ed25519 verification through libsodium (§10: as crypto_sign_detached)."""

    def __init__(self):
        self.lib = ctypes.CDLL(ctypes.util.find_library("sodium") or "libsodium.so.23")
        if self.lib.sodium_init() < 0:
            raise RuntimeError("sodium_init failed")
        self.lib.crypto_sign_verify_detached.argtypes = [ctypes.c_char_p, ctypes.c_char_p, ctypes.c_ulonglong,
                                                         ctypes.c_char_p]

    def verify(self, signature, message, public_key):
        return self.lib.crypto_sign_verify_detached(signature, message, len(message), public_key) == 0


def read_public_key(path):
    """README, signed broadcasts: one line, `meshcast-ed25519-public` and the 32-byte key in hex."""
    tag, key = open(path).read().split()
    if tag != "meshcast-ed25519-public" or len(bytes.fromhex(key)) != 32:
        raise ValueError(f"{path}: not a meshcast public key")
    return bytes.fromhex(key)


# §1: frames, checked in the document's rejection order.
def decode_frame(datagram, public_key, sodium):
    require(len(datagram) >= HEADER + CRC, "§1", "a datagram has at least 28 bytes (truncated)")
    magic, version, kind, flags, session, sequence, length, reserved = struct.unpack_from("<IBBHQIHH", datagram)
    require(magic == MAGIC, "§1", "magic is 0x5453434D (bad_magic)", hex(magic))
    require(version == 1, "§1", "version is 1 (bad_version)", version)
    signed = bool(flags & 1)
    expected = HEADER + length + CRC + (SIGNATURE if signed else 0)
    require(len(datagram) == expected, "§1", "size is 24 + L + 4 (+ 64 signed) (bad_length)",
            f"{len(datagram)} bytes, L = {length}")
    crc, = struct.unpack_from("<I", datagram, HEADER + length)
    require(crc == crc32c(datagram[:HEADER + length]), "§1", "CRC32C over bytes 0 … 24+L-1 (bad_crc)")
    require(kind in (ANNOUNCE, BASE, VERTICES), "§1", "type is 1, 2 or 3 (bad_type)", kind)
    require(reserved == 0 and flags & ~1 == 0, "§1", "reserved field and unknown flags are 0 (bad_reserved)")
    # §10: a signing server signs every datagram, an unsigned one none.
    require(signed == (public_key is not None), "§10", "flag bit 0 is set exactly when the server signs")
    if signed:
        end = HEADER + length + CRC
        require(sodium.verify(datagram[end:], datagram[:end], public_key), "§10",
                "the signature verifies with the public key, over header, payload and CRC", f"sequence {sequence}")
    return dict(kind=kind, session=session, sequence=sequence, payload=datagram[HEADER:HEADER + length],
                size=len(datagram))


# §3: ANNOUNCE.
ANNOUNCE_FIELDS = ("base_vertices", "base_faces", "base_edges", "N", "m", "k", "j", "P", "F", "blob_size",
                   "blob_crc", "packets_per_cycle")


def decode_announce(payload):
    n = payload[0] if payload else 0
    require(len(payload) == 126 + n, "§3", "ANNOUNCE payload is exactly 126 + n bytes", len(payload))
    name = payload[1:1 + n]
    at = 1 + n
    a = dict(name=name, box=struct.unpack_from("<6d", payload, at), B=payload[at + 48])
    a.update(zip(ANNOUNCE_FIELDS, struct.unpack_from("<12I", payload, at + 49)))
    a["cycle_us"], = struct.unpack_from("<Q", payload, at + 97)
    a["flips"] = struct.unpack_from("<4f", payload, at + 105)
    a["budget"], = struct.unpack_from("<I", payload, at + 121)
    require(n <= 64, "§3", "name length ≤ 64", n)
    require(all(0x20 <= c <= 0x7E and c not in b"/\\" for c in name), "§3",
            "name is printable ASCII without / or \\", name)
    box = a["box"]
    require(all(math.isfinite(v) for v in box) and all(box[i] < box[i + 3] for i in range(3)), "§3",
            "box is finite with min < max on every axis", box)
    require(8 <= a["B"] <= 24, "§3", "B is 8 … 24", a["B"])
    require(3 <= a["base_vertices"] <= 2**20, "§3", "base vertices 3 … 2^20")
    require(1 <= a["base_faces"] <= 2**21, "§3", "base faces 1 … 2^21")
    require(a["base_edges"] <= 3 * a["base_faces"], "§3", "base feature edges ≤ 3 × base faces")
    N, m, k, j, P, F = (a[f] for f in ("N", "m", "k", "j", "P", "F"))
    require(N <= 2**28, "§3", "N ≤ 2^28")
    require(m >= 1 or N == 0, "§3", "m ≥ 1 when N > 0")
    require(k == (ceil_div(N, m) if m else 0), "§3", "k is exactly ⌈N / m⌉", f"k = {k}, N = {N}, m = {m}")
    require(1 <= j <= max(k, 1), "§3", "j is 1 … max(k, 1)", j)
    require(k <= P <= N, "§3", "k ≤ P ≤ N", f"P = {P}")
    require(1 <= F <= 65536, "§3", "F is 1 … 65536", F)
    require(F <= a["blob_size"] <= 64 << 20, "§3", "F ≤ blob size ≤ 64 MiB", a["blob_size"])
    require(a["packets_per_cycle"] == j * (1 + F) + P, "§3", "packets per cycle is exactly j(1 + F) + P",
            a["packets_per_cycle"])
    require(a["cycle_us"] <= 7 * 86400 * 10**6, "§3", "cycle duration ≤ one week")
    require(all(math.isfinite(f) and 0 <= f <= 360 for f in a["flips"]), "§3", "flip thresholds finite, 0 … 360")
    require(a["budget"] <= 65536, "§3", "flip budget ≤ 65536")
    return a


# §4: BASE fragments and the base blob.
def decode_base(payload):
    require(len(payload) > 16, "§4", "a BASE fragment holds at least 1 blob byte")
    index, count, size, offset = struct.unpack_from("<4I", payload)
    data = payload[16:]
    require(index < count and size >= 1, "§4", "fragment index < count, blob size ≥ 1")
    require(offset + len(data) <= size, "§4", "offset + bytes ≤ blob size")
    return index, count, size, offset, data


def decode_blob(blob, a):
    require(len(blob) >= 12, "§4", "the base blob starts with V, T and E")
    V, T, E = struct.unpack_from("<3I", blob)
    require((V, T, E) == (a["base_vertices"], a["base_faces"], a["base_edges"]), "§4",
            "the blob's V, T, E are the announced base counts", (V, T, E))
    B, I = a["B"], max(1, (V - 1).bit_length())  # I = ⌈log2 V⌉, at least 1
    sizes = [ceil_div(3 * V * B, 8), ceil_div(3 * T * I, 8), ceil_div(2 * E * I, 8), ceil_div(V, 8)]
    require(len(blob) == 12 + sum(sizes), "§4", "the blob's size is exactly the sum of its sections",
            f"{len(blob)} ≠ 12 + {' + '.join(map(str, sizes))}")
    sections, at = [], 12
    for size, bits, count, what in zip(sizes, (B, I, I, 1), (3 * V, 3 * T, 2 * E, V),
                                       ("positions", "faces", "feature edges", "feature bitmap")):
        sections.append(unpack_bits(blob[at:at + size], bits, count, "§4", "base blob " + what))
        at += size
    require(all(i < V for i in sections[1] + sections[2]), "§4", "every face and edge index < V (index_out_of_range)")
    return triples(sections[0])


# §5: VERTICES.
def decode_vertices(payload, B):
    require(len(payload) >= 16, "§5", "a VERTICES payload has its 16-byte header")
    index, chunk, rank, c, bits, reserved = struct.unpack_from("<IIIHBB", payload)
    require(c >= 1 and bits == B and reserved == 0, "§5", "count ≥ 1, B as announced, reserved 0",
            f"c = {c}, B = {bits}, reserved = {reserved}")
    bitmap, positions = ceil_div(c, 8), ceil_div(3 * c * B, 8)
    require(len(payload) == 16 + bitmap + positions, "§5", "VERTICES payload is exactly 16 + ⌈c/8⌉ + ⌈3cB/8⌉",
            f"{len(payload)} bytes for c = {c}")
    features = unpack_bits(payload[16:16 + bitmap], 1, c, "§5", "feature bitmap")
    vertices = triples(unpack_bits(payload[16 + bitmap:], B, 3 * c, "§5", "positions"))
    return (index, chunk, rank, c), features, vertices


def vertices_per_packet(capacity, B):
    """§5: the most vertices a VERTICES payload of `capacity` bytes takes."""
    c = 0
    while 16 + ceil_div(c + 1, 8) + ceil_div(3 * (c + 1) * B, 8) <= capacity:
        c += 1
    return c


def expected_packets(a, per_packet):
    """§5 and §6: (packet index, chunk, rank, count) of each VERTICES packet, in cycle order.

    A chunk is cut into full packets and one with the rest; packet indices and ranks run in
    stream order; S_r sends the chunks i with i mod j = r, in chunk order."""
    N, m, k, j = a["N"], a["m"], a["k"], a["j"]
    by_chunk = [[] for _ in range(k)]
    index = 0
    for chunk in range(k):
        for rank in range(chunk * m, min((chunk + 1) * m, N), per_packet):
            by_chunk[chunk].append((index, chunk, rank, min(per_packet, min((chunk + 1) * m, N) - rank)))
            index += 1
    return [[p for chunk in range(r, k, j) for p in by_chunk[chunk]] for r in range(j)]


# §6: one cycle, B S_0 B S_1 … B S_(j-1), with every rule of §3 to §5 on its datagrams.
def check_cycle(frames, packet_size, signed):
    require(frames[0]["kind"] == ANNOUNCE, "§6", "a cycle starts with ANNOUNCE")
    a = decode_announce(frames[0]["payload"])
    require(len(frames) == a["packets_per_cycle"], "§6", "a cycle is packets_per_cycle datagrams", len(frames))
    capacity = packet_size - HEADER - CRC - (SIGNATURE if signed else 0)  # §1, §10
    fragment = capacity - 16
    require(a["F"] == ceil_div(a["blob_size"], fragment), "§4",
            "fragments are cut at the payload capacity less 16: F = ⌈blob size / fragment⌉", f"F = {a['F']}")
    per_packet = vertices_per_packet(capacity, a["B"])
    cycle = expected_packets(a, per_packet)
    require(a["P"] == sum(map(len, cycle)), "§5", "P: each chunk cut into full packets, then one with the rest",
            f"P = {a['P']}, {per_packet} vertices a packet")
    stream = [None] * a["N"]
    features = [None] * a["N"]
    blobs = set()
    at = 0
    for r, packets in enumerate(cycle):
        require(frames[at]["kind"] == ANNOUNCE and frames[at]["payload"] == frames[0]["payload"], "§6",
                f"B of S_{r} starts with the same ANNOUNCE", f"sequence {at}")
        at += 1
        blob = bytearray(a["blob_size"])
        for i in range(a["F"]):
            f = frames[at]
            require(f["kind"] == BASE, "§6", "ANNOUNCE is followed by the F BASE fragments", f"sequence {at}")
            index, count, size, offset, data = decode_base(f["payload"])
            require((index, count, size) == (i, a["F"], a["blob_size"]), "§4/§6",
                    "fragments in index order, with the announced count and blob size", f"sequence {at}")
            require(offset == i * fragment and len(data) == min(fragment, size - offset), "§4",
                    "fragment i holds the blob from i × fragment size, the last one the rest",
                    f"fragment {i}: offset {offset}, {len(data)} bytes")
            blob[offset:offset + len(data)] = data
            at += 1
        require(crc32c(blob) == a["blob_crc"], "§4", "the assembled blob's CRC32C is the announced one")
        blobs.add(bytes(blob))
        for expected in packets:
            f = frames[at]
            require(f["kind"] == VERTICES, "§6", f"S_{r} holds the VERTICES packets of chunks i ≡ {r} mod j",
                    f"sequence {at}")
            header, bits, vertices = decode_vertices(f["payload"], a["B"])
            require(header == expected, "§5/§6", "packets in cycle order: (index, chunk, rank, count) of stream "
                    "order, chunks cut into full packets then the rest, S_r the chunks i mod j = r",
                    f"sequence {at} is {header}, expected {expected}")
            stream[header[2]:header[2] + header[3]] = vertices
            features[header[2]:header[2] + header[3]] = bits
            at += 1
    require(at == len(frames), "§6", "every vertex packet appears exactly once per cycle (nothing else follows)")
    require(len(blobs) == 1, "§4", "every repetition carries the same blob")
    blob = blobs.pop()
    exact_us = Fraction(sum(f["size"] + IPV4_UDP_HEADERS for f in frames) * 8 * 10**6, RATE)
    require(abs(a["cycle_us"] - exact_us) <= Fraction(1, 2), "§3",
            "cycle duration is Σ(size + 28) × 8 / rate × 10^6, rounded",
            f"{a['cycle_us']} µs announced, {float(exact_us):.1f} sent")
    return dict(announce=a, blob=blob, base=decode_blob(blob, a), stream=stream, features=features,
                per_packet=per_packet)


# §2: every position on the wire is an input vertex quantized over the announced box.
def read_off(path):
    """The vertices of an OFF file as f32, which is how the server holds them (§2)."""
    words = [w for line in open(path) for w in line.split("#", 1)[0].split()]
    count = int(words[1])
    return triples(array.array("f", map(float, words[4:4 + 3 * count])).tolist())


def check_positions(points, wire, a):
    box, top = a["box"], (1 << a["B"]) - 1
    low = [min(p[i] for p in points) for i in range(3)]
    high = [max(p[i] for p in points) for i in range(3)]
    pad = max(high[i] - low[i] for i in range(3)) * 1e-3
    widened = tuple(low[i] - pad for i in range(3)) + tuple(high[i] + pad for i in range(3))
    require(all(math.isclose(box[i], widened[i], rel_tol=1e-12, abs_tol=1e-12) for i in range(6)), "§2",
            "the box is the vertices' bounding box widened by 10^-3 of its longest side", f"{box} ≠ {widened}")
    steps = [(box[i + 3] - box[i]) / top for i in range(3)]
    grid = {tuple(min(max(math.floor((p[i] - box[i]) / steps[i] + 0.5), 0), top) for i in range(3)) for p in points}
    strays = [q for q in wire if q not in grid]
    require(not strays, "§2", "every position is round((p - min) / step) of a model vertex, halves up",
            f"{len(strays)} of {len(wire)} are not, e.g. {strays[:1]}")


# §7: the .mcs stream file.
def decode_mcs(data):
    require(data[:8] == b"MESHCAST", "§7", "a .mcs file starts with MESHCAST")
    version, reserved, size = struct.unpack_from("<IIQ", data, 8)
    require(version == 1 and reserved == 0, "§7", "file version 1, reserved 0")
    require(size <= 2**34 and len(data) == 24 + size + 4, "§7", "the file's size is exactly 24 + S + 4")
    require(struct.unpack_from("<I", data, 24 + size)[0] == crc32c(data[:24 + size]), "§7", "CRC32C of the file")
    body = data[24:24 + size]
    n = body[0]
    at = 1 + n
    # name, box (48), B (1), four flip thresholds (16), budget, m and blob size (4 each)
    f = dict(name=body[1:at], box=struct.unpack_from("<6d", body, at), B=body[at + 48],
             flips=struct.unpack_from("<4f", body, at + 49))
    f["budget"], f["m"], blob_size = struct.unpack_from("<3I", body, at + 65)
    at += 77
    f["blob"] = body[at:at + blob_size]
    f["N"], = struct.unpack_from("<I", body, at + blob_size)
    at += blob_size + 4
    bitmap, positions = ceil_div(f["N"], 8), ceil_div(3 * f["N"] * f["B"], 8)
    require(len(body) == at + bitmap + positions, "§7", "the body ends with the bitmap and the positions")
    f["features"] = unpack_bits(body[at:at + bitmap], 1, f["N"], "§7", "feature bitmap")
    f["stream"] = triples(unpack_bits(body[at + bitmap:], f["B"], 3 * f["N"], "§7", "positions"))
    return f


def check_mcs_matches(f, cycle):
    a = cycle["announce"]
    for field in ("name", "box", "B", "flips", "budget", "m", "N"):
        require(f[field] == a[field], "§7", f"the .mcs {field} is the announced one", f"{f[field]} ≠ {a[field]}")
    require(f["blob"] == cycle["blob"], "§7", "the .mcs base blob is the one on the wire")
    require(f["stream"] == cycle["stream"] and f["features"] == cycle["features"], "§7",
            "the .mcs stream vertices are the wire's, in rank order, with the same feature bits")


# Capture: join before the server starts, hold both cycles in the socket's buffer, decode afterwards.
SO_RXQ_OVFL = 40  # Linux: the socket's drop count arrives with each datagram


def receiver(group, port):
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 8 << 20)
    sock.setsockopt(socket.SOL_SOCKET, SO_RXQ_OVFL, 1)
    sock.bind((group, port))
    sock.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP, socket.inet_aton(group) + socket.inet_aton(LOOPBACK))
    return sock


def capture(argv, group, port, log_path):
    """Runs the server for its --cycles and returns every datagram it sent to the group, and the socket's drops."""
    datagrams, drops = [], 0
    with receiver(group, port) as sock, open(log_path, "w+") as log:
        server = subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT)
        try:
            deadline = time.monotonic() + SERVER_SECONDS
            sock.settimeout(0.2)
            while True:
                try:
                    data, ancillary, _, _ = sock.recvmsg(65535, socket.CMSG_SPACE(4))
                except socket.timeout:
                    if server.poll() is not None:
                        break  # it has exited and the queue is empty
                    if time.monotonic() > deadline:
                        raise RuntimeError(f"meshcast-server sent no {CYCLES} cycles in {SERVER_SECONDS} s")
                    continue
                datagrams.append(data)
                for level, kind, value in ancillary:
                    if level == socket.SOL_SOCKET and kind == SO_RXQ_OVFL:
                        drops = struct.unpack("<I", value[:4])[0]
        finally:
            if server.poll() is None:
                server.kill()
            server.wait()
        log.seek(0)
        if server.returncode != 0:
            raise RuntimeError(f"{' '.join(argv)} exited {server.returncode}:\n{log.read()}")
    return datagrams, drops


def split_cycles(datagrams, drops):
    """The cycles of a capture, by sequence number; missing datagrams raise Lost, not a violation."""
    cycles = []
    for data in datagrams:
        sequence = struct.unpack_from("<I", data, 16)[0] if len(data) >= 20 else -1
        if sequence == 0:
            cycles.append([])
        elif not cycles or sequence != len(cycles[-1]):
            raise Lost(f"sequence {sequence} follows {len(cycles[-1]) - 1 if cycles else 'nothing'}; "
                       f"the socket counted {drops} drops")
        cycles[-1].append(data)
    if len(cycles) != CYCLES or len({len(c) for c in cycles}) != 1:
        raise Lost(f"{len(cycles)} cycles of {[len(c) for c in cycles]} datagrams for --cycles {CYCLES}; "
                   f"the socket counted {drops} drops")
    return cycles


def check_capture(datagrams, drops, run, key, sodium, points, mcs):
    """Every rule on one run's capture; returns the session id and a summary line."""
    cycles = split_cycles(datagrams, drops)
    frames = [[decode_frame(d, key, sodium) for d in cycle] for cycle in cycles]
    require(len({f["session"] for c in frames for f in c}) == 1, "§1", "one session id throughout a broadcast")
    largest = max(len(d) for d in datagrams)
    require(largest <= run.packet_size, "§1", "a datagram is at most --packet-size bytes", largest)
    require(cycles[0] == cycles[1], "§6", "the cycle repeats: the second is the first, byte for byte")
    cycle = check_cycle(frames[0], run.packet_size, key is not None)
    a = cycle["announce"]
    if (run.packet_size, a["B"]) == (1200, 16):
        # §2 and §10 give these figures.
        want = (178, 1199) if key else (188, 1196)
        got = (cycle["per_packet"], max(f["size"] for f in frames[0] if f["kind"] == VERTICES))
        require(got == want, "§2/§10", "at 1200 bytes and B = 16 a full VERTICES datagram has 188 vertices in 1196 "
                "bytes, 178 in 1199 signed", got)
    check_positions(points, cycle["base"] + cycle["stream"], a)
    if run.model == "mcs":
        check_mcs_matches(mcs, cycle)
    return frames[0][0]["session"], (f"{len(datagrams)} datagrams, {a['packets_per_cycle']} a cycle (j {a['j']}, "
                                     f"F {a['F']}, P {a['P']}, {cycle['per_packet']} vertices a packet), "
                                     f"{a['cycle_us']} µs a cycle")


Run = collections.namedtuple("Run", "name model packet_size signed options")
RUNS = [
    Run("a: .mcs, j 3", "mcs", 1200, False, ["--j", "3"]),
    Run("b: .mcs, j 3, signed", "mcs", 1200, True, ["--j", "3"]),
    Run("c: mesh, B 24, 512-byte datagrams", "mesh", 512, False, ["--quant-bits", "24", "--j", "2"]),
    Run("d: .mcs, 65000-byte datagrams", "mcs", 65000, False, []),
]
LOOPBACK = "127.0.0.1"
CYCLES = 2
SERVER_SECONDS = 90  # a sanitizer build prepares a mesh for seconds before it sends


def endpoint(n):
    """A group and port of this process, as the C++ loopback tests pick theirs (n 200 … 220: not theirs)."""
    pid = os.getpid()
    return f"239.255.{pid % 250}.{n}", 20000 + (pid * 7 + n) % 40000


def tool(args, name, *argv):
    run = subprocess.run([os.path.join(args.bin, name), *argv], capture_output=True, text=True)
    if run.returncode != 0:
        raise RuntimeError(f"{name} {' '.join(argv)} exited {run.returncode}:\n{run.stdout}{run.stderr}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bin", required=True, help="folder of meshcast-server, meshcast-prep, meshcast-keygen")
    parser.add_argument("--data", required=True, help="folder of the test models (fandisk.off)")
    args = parser.parse_args()
    require(crc32c(b"123456789") == 0xE3069283, "preamble", 'CRC32C("123456789") is 0xE3069283')
    start = time.monotonic()
    sodium = Sodium()
    mesh = os.path.join(args.data, "fandisk.off")
    points = read_off(mesh)
    sessions = {}
    with tempfile.TemporaryDirectory(prefix="meshcast-wire-") as tmp:
        tool(args, "meshcast-prep", mesh, "-o", os.path.join(tmp, "fandisk.mcs"), "--log-level", "warn")
        tool(args, "meshcast-keygen", "--secret", os.path.join(tmp, "key"))
        key = read_public_key(os.path.join(tmp, "key.pub"))
        mcs = decode_mcs(open(os.path.join(tmp, "fandisk.mcs"), "rb").read())
        for n, run in enumerate(RUNS, 200):
            group, port = endpoint(n)
            argv = [os.path.join(args.bin, "meshcast-server"), "--model",
                    os.path.join(tmp, "fandisk.mcs") if run.model == "mcs" else mesh, "--group", f"{group}:{port}",
                    "--interface", LOOPBACK, "--rate", str(RATE), "--cycles", str(CYCLES),
                    "--packet-size", str(run.packet_size), *run.options]
            if run.signed:
                argv += ["--sign-key", os.path.join(tmp, "key")]
            for attempt in (1, 2):
                try:
                    datagrams, drops = capture(argv, group, port, os.path.join(tmp, "server.log"))
                    sessions[run.name], summary = check_capture(datagrams, drops, run, key if run.signed else None,
                                                                sodium, points, mcs)
                    break
                except Lost as lost:
                    if attempt == 2:
                        print(f"FAIL [{run.name}]: datagrams missing in both tries ({lost}): lost on loopback if "
                              "the socket counted drops, else a server that skips sequence numbers (§6)")
                        return 1
                    print(f"[{run.name}] datagrams missing ({lost}): a loaded host can lose some on loopback; "
                          "once more")
                except (Violation, RuntimeError) as error:
                    print(f"FAIL [{run.name}]: {error}")
                    return 1
            print(f"ok [{run.name}]: {summary}")
    # §10: signing cuts the payloads shorter, so it changes the session.
    require(sessions[RUNS[0].name] != sessions[RUNS[1].name], "§10", "the session id changes when signing is on")
    print(f"wire conformance: {len(RUNS)} broadcasts conform to PROTOCOL.md ({time.monotonic() - start:.1f} s)")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except (Violation, RuntimeError) as error:
        print(f"FAIL: {error}")
        sys.exit(1)
