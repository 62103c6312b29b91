#!/usr/bin/env python3
"""A .tlut (format version 1) reader written from format/SPEC.md and tests/conformance/README.md alone,
without reading lucent's C++: proof that the spec is enough. Python 3, standard library only.

    spec_reader.py FILE.tlut    -> one JSON object on stdout (tests/conformance/README.md)
"""
import json
import math
import struct
import sys

IDENT = bytes([0xAB, ord('T'), ord('L'), ord('U'), ord('T'), ord(' '), ord('1'), 0xBB, 0x0D, 0x0A, 0x1A, 0x0A])

# ---- CRC-32C ----
_T = []
for _n in range(256):
    _c = _n
    for _ in range(8):
        _c = (_c >> 1) ^ 0x82F63B78 if _c & 1 else _c >> 1
    _T.append(_c)


def crc32c(data, crc=0xFFFFFFFF):
    t = _T
    for b in data:
        crc = t[(crc ^ b) & 0xFF] ^ (crc >> 8)
    return crc


def crc32c_final(data):
    return crc32c(data) ^ 0xFFFFFFFF


assert crc32c_final(b"123456789") == 0xE3069283


class Fail(Exception):
    def __init__(self, name):
        super().__init__(name)
        self.name = name


def u16(b, o):
    return struct.unpack_from('<H', b, o)[0]


def u32(b, o):
    return struct.unpack_from('<I', b, o)[0]


def u64(b, o):
    return struct.unpack_from('<Q', b, o)[0]


def f64(b, o):
    return struct.unpack_from('<d', b, o)[0]


def align8(x):
    return (x + 7) & ~7


def parse_channel_header(sec, M, bits):
    """Check 12: channel header, name, maxError, codec sizes. Returns a dict or raises INVALID_CHANNEL."""
    bad = Fail('INVALID_CHANNEL')
    L = len(sec)
    if L < 32:
        raise bad
    codec = u32(sec, 0)
    flags = u32(sec, 4)
    scale = f64(sec, 8)
    value_count = u64(sec, 16)
    name_bytes = u16(sec, 24)
    max_error = sec[26]
    reserved0 = sec[27]
    reserved1 = u32(sec, 28)
    if codec not in (0, 1, 2):
        raise bad
    if flags != 0 or reserved0 != 0 or reserved1 != 0:
        raise bad
    if not math.isfinite(scale) or not (scale >= 0):
        raise bad
    if value_count != M * (M + 1) // 2:
        raise bad
    if name_bytes > 255:
        raise bad
    if 32 + name_bytes > L:
        raise bad
    name_raw = bytes(sec[32:32 + name_bytes])
    if b'\x00' in name_raw:
        raise bad
    # SPEC.md 5: the name is informative; readers do not reject its encoding.
    name = name_raw.decode('utf-8', errors='replace')
    data_off = align8(32 + name_bytes)
    if data_off > L:
        raise bad
    if any(sec[32 + name_bytes:data_off]):
        raise bad
    if max_error > 15:
        raise bad
    if max_error > 0 and codec not in (1, 2):
        raise bad
    cd = sec[data_off:]
    ch = dict(codec=codec, scale=scale, name=name, max_error=max_error, data=cd)
    if codec == 0:
        if len(cd) != value_count * bits // 8:
            raise bad
    else:
        # 5.4 (codec 1, 8 states) and 5.4.9 (codec 2, 32 states): the same
        # header with more states, so the fields after them move.
        n_states = 8 if codec == 1 else 32
        head = 1040 + 4 * n_states + 8
        if len(cd) < head:
            raise bad
        freqs = [[u16(cd, (c * 32 + t) * 2) for t in range(32)] for c in range(16)]
        stream_bytes = u64(cd, 1024)
        extra_bytes = u64(cd, 1032)
        states = [u32(cd, 1040 + 4 * s) for s in range(n_states)]
        length_mul = u32(cd, 1040 + 4 * n_states)
        length_shift = cd[1044 + 4 * n_states]
        if any(cd[1045 + 4 * n_states:head]):
            raise bad
        if stream_bytes % 2 != 0:
            raise bad
        if len(cd) != head + stream_bytes + extra_bytes:
            raise bad
        # (a state below 2^16 is CORRUPT_STREAM, check 14: see decode_prans)
        if length_mul == 0:
            if length_shift != 0:
                raise bad
        else:
            if not (1 <= length_mul <= (1 << 26) - 1):
                raise bad
            if not (1 <= length_shift <= 52):
                raise bad
        ch.update(freqs=freqs, stream_bytes=stream_bytes, extra_bytes=extra_bytes, states=states,
                  length_mul=length_mul, length_shift=length_shift, head=head)
    return ch


def decode_raw(ch, M, bits):
    cd = ch['data']
    n = M * (M + 1) // 2
    if bits == 8:
        return list(cd[:n])
    return list(struct.unpack_from('<%dH' % n, cd, 0))


def decode_prans(ch, cells, M, bits):
    corrupt = Fail('CORRUPT_STREAM')
    cd = ch['data']
    freqs = ch['freqs']
    max_code = (1 << bits) - 1
    # frequency table validity (5.4.5)
    cums = []
    used_ok = []
    for c in range(16):
        f = freqs[c]
        s = sum(f)
        if s == 0:
            used_ok.append(False)
        else:
            if s != 4096 or any(v > 4095 for v in f):
                raise corrupt
            used_ok.append(True)
        cum = []
        acc = 0
        for v in f:
            cum.append(acc)
            acc += v
        cums.append(cum)
    # slot -> token lookup per context
    lut = []
    for c in range(16):
        if not used_ok[c]:
            lut.append(None)
            continue
        tbl = [0] * 4096
        for t in range(32):
            for s in range(cums[c][t], cums[c][t] + freqs[c][t]):
                tbl[s] = t
        lut.append(tbl)

    stream_bytes = ch['stream_bytes']
    extra_bytes = ch['extra_bytes']
    head = ch['head']
    stream = cd[head:head + stream_bytes]
    extra = cd[head + stream_bytes:head + stream_bytes + extra_bytes]
    n_words = stream_bytes // 2
    word_pos = 0
    bit_pos = 0
    extra_bits_total = extra_bytes * 8
    x = list(ch['states'])
    if any(s < (1 << 16) for s in x):
        raise corrupt
    n_states = len(x)
    lm = ch['length_mul']
    ls = ch['length_shift']
    delta = ch['max_error']
    qstep = 2 * delta + 1

    P = [[v[a] * 256 + (o[a] // 256) for a in range(3)] for (v, o) in cells]

    out = []
    k = 0
    E_prev = []
    for j in range(M):
        E_cur = [0] * (j + 1)
        Pj = P[j]
        for i in range(j + 1):
            # context
            if i == j:
                ctx = 0
            else:
                b = E_prev[i]
                c = E_prev[i - 1] if i > 0 else b
                d = E_prev[i + 1] if i + 1 < j else b
                g = abs(b - c) + abs(d - b)
                ctx = min(g, 32767).bit_length()
            # prediction
            if i == j:
                pred = 0
            elif i == 0:
                pred = E_prev[0]
            else:
                pred = E_cur[i - 1] + E_prev[i] - E_prev[i - 1]
            # rANS
            tbl = lut[ctx]
            if tbl is None:
                raise corrupt
            si = k % n_states
            xs = x[si]
            slot = xs & 4095
            token = tbl[slot]
            xs = freqs[ctx][token] * (xs >> 12) + slot - cums[ctx][token]
            if xs < (1 << 16):
                if word_pos >= n_words:
                    raise corrupt
                w = stream[2 * word_pos] | (stream[2 * word_pos + 1] << 8)
                word_pos += 1
                xs = (xs << 16) | w
            x[si] = xs
            if token < 16:
                u = token
            else:
                nb = token - 12
                if nb > bits + 2:
                    raise corrupt
                if bit_pos + nb > extra_bits_total:
                    raise corrupt
                v = 0
                for q in range(nb):
                    p = bit_pos + q
                    v |= ((extra[p >> 3] >> (p & 7)) & 1) << q
                bit_pos += nb
                u = (1 << nb) + v
            r = u // 2 if u % 2 == 0 else -(u + 1) // 2
            # length prediction
            if lm == 0:
                Lc = 0
            else:
                Pi = P[i]
                n = (Pi[0] - Pj[0]) ** 2 + (Pi[1] - Pj[1]) ** 2 + (Pi[2] - Pj[2]) ** 2
                root = int(math.floor(math.sqrt(float(n))))
                Lc = min(max_code, (root * lm + (1 << (ls - 1))) >> ls)
            if delta == 0:
                e = pred + r
                code = Lc - e
                if code < 0 or code > max_code:
                    raise corrupt
            else:
                ep = pred + r * qstep
                code = min(max_code, max(0, Lc - ep))
                e = Lc - code
            E_cur[i] = e
            out.append(code)
            k += 1
        E_prev = E_cur
    # final checks
    if any(s != (1 << 16) for s in x):
        raise corrupt
    if word_pos != n_words:
        raise corrupt
    remaining = extra_bits_total - bit_pos
    if remaining >= 8:
        raise corrupt
    for p in range(bit_pos, extra_bits_total):
        if (extra[p >> 3] >> (p & 7)) & 1:
            raise corrupt
    return out


def read(buf):
    size = len(buf)
    # 1
    n = min(12, size)
    if buf[:n] != IDENT[:n]:
        raise Fail('BAD_IDENTIFIER')
    # 2
    if size < 96:
        raise Fail('TRUNCATED')
    # 3
    if u32(buf, 12) != 1:
        raise Fail('UNSUPPORTED_VERSION')
    file_bytes = u64(buf, 72)
    # 4, 5
    if file_bytes > size:
        raise Fail('TRUNCATED')
    if file_bytes < size:
        raise Fail('TRAILING_BYTES')
    # 6
    sc = u32(buf, 36)
    table_end = 96 + 32 * sc
    if not (2 <= sc <= 64) or table_end > file_bytes:
        raise Fail('INVALID_HEADER')
    # 7
    crc = crc32c(buf[0:92])
    crc = crc32c(buf[96:table_end], crc) ^ 0xFFFFFFFF
    if crc != u32(buf, 92):
        raise Fail('BAD_HEADER_CHECKSUM')
    # 8
    M = u32(buf, 16)
    C = u16(buf, 20)
    bits = buf[22]
    endpoint = buf[23]
    dims = [u32(buf, 24 + 4 * a) for a in range(3)]
    origin = [f64(buf, 40 + 8 * a) for a in range(3)]
    voxel = f64(buf, 64)
    flags = u32(buf, 80)
    res = [u32(buf, 84), u32(buf, 88)]
    bad = Fail('INVALID_HEADER')
    if not (1 <= M <= 65535):
        raise bad
    if not (1 <= C <= 16):
        raise bad
    if bits not in (8, 16):
        raise bad
    if endpoint not in (0, 1):
        raise bad
    if any(not (1 <= d <= 65535) for d in dims):
        raise bad
    if any(not math.isfinite(o) for o in origin):
        raise bad
    if not math.isfinite(voxel) or not (voxel > 0):
        raise bad
    # SPEC.md 3.2, extent: the grid within +-1e30 on every axis.
    if any(abs(origin[a]) > 1e30 or abs(origin[a] + dims[a] * voxel) > 1e30 for a in range(3)):
        raise bad
    if flags != 0 or any(res):
        raise bad
    # 9
    bad = Fail('INVALID_SECTION_TABLE')
    entries = []
    pos = table_end
    n_cells = 0
    n_chan = 0
    for s in range(sc):
        eo = 96 + 32 * s
        kind = u32(buf, eo)
        index = u32(buf, eo + 4)
        off = u64(buf, eo + 8)
        length = u64(buf, eo + 16)
        cks = u32(buf, eo + 24)
        rsv = u32(buf, eo + 28)
        if rsv != 0:
            raise bad
        start = align8(pos)
        if off != start:
            raise bad
        if start > file_bytes or length > file_bytes - start:
            raise bad
        if any(buf[pos:start]):
            raise bad
        if kind == 1:
            if s != 0 or index != 0:
                raise bad
            n_cells += 1
        elif kind == 2:
            if index != n_chan:
                raise bad
            n_chan += 1
            if n_chan > C:
                raise bad
        elif kind >= 0x80000000:
            if index != 0:
                raise bad
        else:
            raise bad
        if s == 0 and kind != 1:
            raise bad
        entries.append((kind, index, off, length, cks))
        pos = start + length
    if pos != file_bytes:
        raise bad
    if n_cells != 1 or n_chan != C:
        raise bad
    # 10
    for (kind, index, off, length, cks) in entries:
        if crc32c_final(buf[off:off + length]) != cks:
            raise Fail('BAD_SECTION_CHECKSUM')
    # 11
    _, _, coff, clen, _ = entries[0]
    if clen != 12 * M:
        raise Fail('INVALID_CELLS')
    # 12
    chans = []
    for (kind, index, off, length, cks) in entries:
        if kind == 2:
            chans.append(parse_channel_header(buf[off:off + length], M, bits))
    # 13
    cells = []
    seen = set()
    for c in range(M):
        ro = coff + 12 * c
        v = [u16(buf, ro + 2 * a) for a in range(3)]
        o = [u16(buf, ro + 6 + 2 * a) for a in range(3)]
        if any(v[a] >= dims[a] for a in range(3)):
            raise Fail('INVALID_CELLS')
        t = tuple(v)
        if t in seen:
            raise Fail('INVALID_CELLS')
        seen.add(t)
        cells.append((v, o))
    # 14
    channel_list = []
    for ch in chans:
        if ch['codec'] == 0:
            codes = decode_raw(ch, M, bits)
        else:
            codes = decode_prans(ch, cells, M, bits)
        channel_list.append({'name': ch['name'], 'scale': ch['scale'], 'codes': codes})

    cell_list = []
    for (v, o) in cells:
        pt = [origin[a] + (v[a] + o[a] / 65536) * voxel for a in range(3)]
        cell_list.append({'voxel': v, 'point': pt})
    return {
        'result': 'OK', 'format_version': 1, 'cells': M, 'channels': C, 'bits': bits,
        'endpoints': 'surface' if endpoint == 0 else 'center',
        'grid': {'origin': origin, 'voxel_size': voxel, 'dims': dims},
        'cell_list': cell_list, 'channel_list': channel_list,
    }


def main():
    if len(sys.argv) != 2:
        print(json.dumps({'result': 'INVALID_ARGUMENT'}))
        return 0
    with open(sys.argv[1], 'rb') as f:
        buf = f.read()
    try:
        res = read(buf)
    except Fail as e:
        res = {'result': e.name}
    sys.stdout.write(json.dumps(res) + '\n')
    return 0


if __name__ == '__main__':
    sys.exit(main())
