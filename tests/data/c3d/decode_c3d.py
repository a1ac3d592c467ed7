#!/usr/bin/env python3
"""Independent decoder of C3D headers/parameters/first frames (struct only), used to
derive the expected values of tests/io/c3d_reader_test.cc."""
import struct, sys

def dec_float(b):
    w0, w1 = struct.unpack('<HH', b)
    u = (w0 << 16) | w1
    if (u >> 23) & 0xff == 0: return 0.0
    return struct.unpack('<f', struct.pack('<I', u))[0] / 4.0

def read(path, frames_to_show=(0,), points_to_show=3, analog_show=3):
    d = open(path, 'rb').read()
    pblock = d[0]
    ps = (pblock - 1) * 512
    proc = d[ps + 3] - 83
    e = '>' if proc == 3 else '<'
    def i16(o): return struct.unpack(e + 'h', d[o:o+2])[0]
    def u16(o): return struct.unpack(e + 'H', d[o:o+2])[0]
    def f32(o): return dec_float(d[o:o+4]) if proc == 2 else struct.unpack(e + 'f', d[o:o+4])[0]
    hdr = dict(npoints=u16(2), analog_per_frame=u16(4), first=u16(6), last=u16(8),
               scale=f32(12), data_start=u16(16), spf=u16(18), rate=f32(20))
    print(path, 'proc', proc, hdr)
    params = {}
    groups = {}
    o = ps + 4
    while True:
        n = struct.unpack('b', d[o:o+1])[0]; gid = struct.unpack('b', d[o+1:o+2])[0]
        if n == 0: break
        name = d[o+2:o+2+abs(n)].decode('latin1').upper()
        p = o + 2 + abs(n)
        nxt = i16(p)
        if gid < 0:
            groups[-gid] = name
        else:
            t = struct.unpack('b', d[p+2:p+3])[0]; nd = d[p+3]
            dims = list(d[p+4:p+4+nd]); q = p + 4 + nd
            cnt = 1
            for x in dims: cnt *= x
            if t == -1:
                raw = d[q:q+cnt]
                if nd <= 1 or dims[0] == 0: val = [raw.decode('latin1')]
                else:
                    w = dims[0]; val = [raw[k*w:(k+1)*w].decode('latin1').rstrip() for k in range(cnt // w)]
            elif t == 1: val = list(d[q:q+cnt])
            elif t == 2: val = [i16(q+2*k) for k in range(cnt)]
            elif t == 4: val = [f32(q+4*k) for k in range(cnt)]
            params[(gid, name)] = (t, dims, val)
        if nxt == 0: break
        o = p + nxt
    P = {}
    for (gid, name), v in params.items():
        P[groups.get(gid, str(gid)) + ':' + name] = v
    for k in sorted(P):
        t, dims, val = P[k]
        s = repr(val if len(val) < 8 else val[:8] + ['...%d' % len(val)])
        print('  ', k, t, dims, s[:200])
    # first frame values
    npts = hdr['npoints']; nan = hdr['analog_per_frame']
    fl = hdr['scale'] < 0
    w = 4 if fl else 2
    frame_bytes = (npts * 4 + nan) * w
    ds = (hdr['data_start'] - 1) * 512
    def val(o):
        return f32(o) if fl else i16(o)
    sc = abs(hdr['scale'])
    for f in frames_to_show:
        base = ds + f * frame_bytes
        for p in range(points_to_show):
            x, y, z, r = [val(base + (4*p + c) * w) for c in range(4)]
            if not fl: x, y, z = x*sc, y*sc, z*sc
            print('   frame', f, 'point', p, x, y, z, 'res', r)
        ab = base + npts * 4 * w
        print('   analog raw', [val(ab + k*w) for k in range(analog_show)])
    return hdr, P, d, proc

if __name__ == '__main__':
    read(sys.argv[1])

def summary(path):
    hdr, P, d, proc = read(path, frames_to_show=(), points_to_show=0)
    import struct
    e = '>' if proc == 3 else '<'
    npts = hdr['npoints']; nan = hdr['analog_per_frame']
    fl = hdr['scale'] < 0; w = 4 if fl else 2
    frame_bytes = (npts * 4 + nan) * w
    ds = (hdr['data_start'] - 1) * 512
    nframes = min(hdr['last'] - hdr['first'] + 1, (len(d) - ds) // frame_bytes)
    def val(o):
        if fl: return struct.unpack(e + 'f', d[o:o+4])[0]
        return struct.unpack(e + 'h', d[o:o+2])[0]
    invalid = [0] * npts
    for f in range(nframes):
        base = ds + f * frame_bytes
        for p in range(npts):
            r = val(base + (4 * p + 3) * w)
            if int(r) < 0 or (fl and struct.unpack('<h', struct.pack('<h', int(r)))[0] < 0): invalid[p] += 1
    labels = P['POINT:LABELS'][2]
    print(path, 'frames', nframes, 'invalid samples total', sum(invalid), 'of', nframes * npts)
    print('  points with gaps:', [(labels[p], invalid[p]) for p in range(npts) if invalid[p]][:12])
    return hdr, P, d, nframes, frame_bytes, ds, val
