"""The malformed volumes of tests/tools/malformed_memory.py: NRRD (raw, gzip, ascii, detached),
NIfTI (.nii, .nii.gz), MetaImage (.mha, .mhd), DICOM directories; plus devices, FIFOs, the fuzz
regressions and (on request) the test fixtures. The meshes are in malformed_corpus_mesh.py."""
import collections
import glob
import os
import struct
import zlib

import malformed_corpus_mesh

GB = 1 << 30
MB = 1 << 20

# culprit: the malformed path; kind: which argument it is ("volume" or "mesh"); valid_need:
# bytes a valid file of the claimed size would need (checked for files of 10 MB and more);
# may_be_valid: a fixture that may be a valid input (only crashes, exit 4 and memory count).
Case = collections.namedtuple("Case", "name kind culprit valid_need may_be_valid",
                              defaults=(0, False))


def compressed_zeros(n_bytes, wbits):
    """A deflate stream (wbits 31: gzip, 15: zlib) of n_bytes zeros, made in 1 MB chunks."""
    z = zlib.compressobj(9, zlib.DEFLATED, wbits)
    chunk = bytes(MB)
    parts = [z.compress(chunk) for _ in range(n_bytes // MB)]
    parts.append(z.compress(bytes(n_bytes % MB)))
    parts.append(z.flush())
    return b"".join(parts)


def write(path, data, sparse_to=0):
    with open(path, "wb") as f:
        f.write(data)
    if sparse_to:
        os.truncate(path, sparse_to)
    return path


def specials(d, names):
    """FIFOs, /dev/zero links and directories under the given names (kind from the name)."""
    out = []
    for name in names:
        p = os.path.join(d, name)
        if name.startswith("fifo"):
            os.mkfifo(p)
        elif name.startswith("zero"):
            os.symlink("/dev/zero", p)
        else:
            os.makedirs(p)
        out.append(p)
    return out


def nrrd_cases(d, bomb_gz, bomb_1g_gz):
    def nrrd(name, sizes, body=b"", type_="uchar", encoding="raw", extra="", sparse_to=0,
             need=0):
        head = ("NRRD0004\ntype: %s\ndimension: 3\nsizes: %s\nspacings: 1 1 1\nencoding: %s\n%s\n"
                % (type_, sizes, encoding, extra)).encode()
        return Case(name, "volume", write(os.path.join(d, name), head + body, sparse_to), need)

    cases = [
        nrrd("sizes_65535cubed.nrrd", "65535 65535 65535", bytes(8)),
        nrrd("sizes_at_cap_truncated.nrrd", "1024 1024 1024", bytes(64)),
        nrrd("sizes_over_cap.nrrd", "1024 1024 1025", bytes(64)),
        nrrd("sizes_under_cap_double.nrrd", "1024 1024 1023", bytes(64), "double"),
        nrrd("sizes_2p63.nrrd", "9223372036854775808 1 1", bytes(8)),
        nrrd("sizes_negative.nrrd", "-1 64 64", bytes(8)),
        nrrd("gzip_bomb_1GB.nrrd", "64 64 64", bomb_1g_gz, encoding="gzip"),
        nrrd("gzip_short_claims_4GB.nrrd", "1024 1024 1024", bomb_1g_gz, "float", "gzip"),
        nrrd("gzip_cut_stream.nrrd", "1024 1024 256", bomb_1g_gz[:len(bomb_1g_gz) // 2],
             encoding="gzip"),
        nrrd("ascii_claims_1e9.nrrd", "1000 1000 1000", b"1 2 3\n", encoding="ascii"),
        nrrd("ascii_one_9MB_token.nrrd", "2 2 2", b"7" * (9 * MB), encoding="ascii"),
        nrrd("ascii_9MB_of_nul.nrrd", "2 2 2", bytes(9 * MB), encoding="ascii"),
        nrrd("ascii_4M_values_for_8.nrrd", "2 2 2", b"1 " * (4 * MB), encoding="ascii"),
        nrrd("byte_skip_2p50.nrrd", "4 4 4", bytes(64), extra="byte skip: 1125899906842624"),
        nrrd("line_skip_2p50.nrrd", "4 4 4", b"1 " * 64, encoding="ascii",
             extra="line skip: 1125899906842624"),
        nrrd("sparse_4GB_plausible.nrrd", "64 64 64", b"", sparse_to=4 * GB, need=64 * 64 * 64),
        nrrd("sparse_4GB_claims_1GB.nrrd", "1024 1024 1024", b"", sparse_to=4 * GB, need=GB),
    ]
    cases.append(Case("header_5MB_no_blank.nrrd", "volume", write(
        os.path.join(d, "header_5MB_no_blank.nrrd"), b"NRRD0004\n" + b"# c\n" * (5 * MB // 4))))
    cases.append(Case("header_9MB_one_line.nrrd", "volume", write(
        os.path.join(d, "header_9MB_one_line.nrrd"), b"NRRD0004\n" + b"x" * (9 * MB))))

    def nhdr(name, data_file, sizes="64 64 64", type_="uchar", encoding="raw", need=0):
        head = ("NRRD0004\ntype: %s\ndimension: 3\nsizes: %s\nencoding: %s\ndata file: %s\n"
                % (type_, sizes, encoding, data_file)).encode()
        return Case(name, "volume", write(os.path.join(d, name), head), need)

    write(os.path.join(d, "sparse.raw"), b"", 4 * GB)
    write(os.path.join(d, "bomb.raw.gz"), bomb_gz)
    specials(d, ["fifo.raw", "zero.raw"])
    cases += [
        nhdr("detached_sparse_4GB.nhdr", "sparse.raw", need=64 ** 3),
        nhdr("detached_sparse_claims_4GB.nhdr", "sparse.raw", "1024 1024 1024", "float",
             need=4 * GB),
        nhdr("detached_gzip_bomb.nhdr", "bomb.raw.gz", encoding="gzip"),
        nhdr("detached_dev_zero.nhdr", "/dev/zero"),
        nhdr("detached_link_dev_zero.nhdr", "zero.raw"),
        nhdr("detached_fifo.nhdr", "fifo.raw"),
        nhdr("detached_ascii_dev_zero.nhdr", "zero.raw", encoding="ascii"),
    ]
    return cases


def nifti_header(dims, datatype, bitpix, vox_offset=352.0, endian="<", ndim=3):
    h = bytearray(348)
    struct.pack_into(endian + "i", h, 0, 348)
    padded = list(dims) + [1] * (7 - len(dims))
    struct.pack_into(endian + "8h", h, 40, ndim, *padded)
    struct.pack_into(endian + "hh", h, 70, datatype, bitpix)
    struct.pack_into(endian + "8f", h, 76, 1, 1, 1, 1, 0, 0, 0, 0)
    struct.pack_into(endian + "f", h, 108, vox_offset)
    h[344:348] = b"n+1\0"
    return bytes(h) + bytes(4)


def nifti_cases(d, bomb_gz, bomb_1g_gz):
    def nii(name, header, body=b"", sparse_to=0, need=0):
        return Case(name, "volume", write(os.path.join(d, name), header + body, sparse_to), need)

    def niigz(name, header, stream):
        # A gzip member holding the header, then the bomb's member: one decompressed stream.
        head = zlib.compressobj(9, zlib.DEFLATED, 31)
        member = head.compress(header) + head.flush()
        return Case(name, "volume", write(os.path.join(d, name), member + stream))

    cases = [
        nii("dims_32767cubed.nii", nifti_header((32767, 32767, 32767), 4, 16)),
        nii("under_cap_truncated.nii", nifti_header((1024, 1024, 1023), 4, 16), bytes(64)),
        nii("vox_offset_1e12.nii", nifti_header((4, 4, 4), 2, 8, 1e12), bytes(64)),
        nii("dims_negative.nii", nifti_header((-5, 4, 4), 2, 8), bytes(64)),
        nii("big_endian_huge.nii", nifti_header((32767, 32767, 2), 16, 32, endian=">")),
        nii("dim7_huge.nii", nifti_header((4, 4, 4, 32767, 32767, 32767, 32767), 2, 8,
                                          ndim=7)),
        nii("sparse_4GB_plausible.nii", nifti_header((64, 64, 64), 2, 8), sparse_to=4 * GB,
            need=64 ** 3),
        niigz("1MB_claims_6GB.nii.gz", nifti_header((1024, 1024, 768), 64, 64), bomb_1g_gz),
        niigz("bomb_1GB.nii.gz", nifti_header((64, 64, 64), 2, 8), bomb_1g_gz),
        niigz("bomb_float_1GB.nii.gz", nifti_header((64, 64, 64), 16, 32), bomb_1g_gz),
        Case("header_only_cut.nii.gz", "volume", write(os.path.join(d, "header_only_cut.nii.gz"),
                                                       zlib.compress(bytes(100))[:20])),
    ]
    return cases


def metaimage_cases(d, bomb_zlib_1g):
    def mha(name, fields, body=b"", sparse_to=0, need=0, data_file="LOCAL"):
        text = "ObjectType = Image\n" + fields + "ElementDataFile = %s\n" % data_file
        return Case(name, "volume", write(os.path.join(d, name), text.encode() + body, sparse_to),
                    need)

    small_stream = zlib.compress(bytes(64 ** 3))
    base = "NDims = 3\nElementSpacing = 1 1 1\nElementType = MET_UCHAR\n"
    write(os.path.join(d, "mhd_sparse.raw"), b"", 4 * GB)
    specials(d, ["fifo_mhd.raw", "zero_mhd.raw"])
    return [
        mha("dimsize_65535cubed.mha", base + "DimSize = 65535 65535 65535\n", bytes(64)),
        mha("under_cap_float_truncated.mha",
            "NDims = 3\nDimSize = 1024 1024 1023\nElementType = MET_FLOAT\n", bytes(64)),
        mha("ndims_minus3.mha", "NDims = -3\nDimSize = 4 4 4\nElementType = MET_UCHAR\n"),
        mha("ndims4_huge.mha", "NDims = 4\nDimSize = 65535 65535 65535 65535\n"
            "ElementType = MET_UCHAR\n"),
        mha("compressed_bomb_1GB.mha", base + "DimSize = 64 64 64\nCompressedData = True\n",
            bomb_zlib_1g),
        mha("compressed_size_1e15.mha", base + "DimSize = 64 64 64\nCompressedData = True\n"
            "CompressedDataSize = 1000000000000000\n", small_stream),
        mha("compressed_size_4GB.mha", base + "DimSize = 64 64 64\nCompressedData = True\n"
            "CompressedDataSize = 4000000000\n", small_stream),
        mha("compressed_size_negative.mha", base + "DimSize = 64 64 64\nCompressedData = True\n"
            "CompressedDataSize = -5\n", small_stream),
        mha("channels_65535.mha", base + "DimSize = 64 64 64\nElementNumberOfChannels = 65535\n"),
        mha("sparse_4GB_plausible.mha", base + "DimSize = 64 64 64\n", sparse_to=4 * GB,
            need=64 ** 3),
        Case("header_5MB_no_datafile.mha", "volume", write(
            os.path.join(d, "header_5MB_no_datafile.mha"), b"NDims = 3\n" * (MB // 2))),
        mha("detached_sparse_4GB.mhd", base + "DimSize = 64 64 64\n", data_file="mhd_sparse.raw",
            need=64 ** 3),
        mha("detached_headersize_2p31.mhd", base + "DimSize = 64 64 64\nHeaderSize = 2147483647\n",
            data_file="mhd_sparse.raw"),
        mha("detached_dev_zero.mhd", base + "DimSize = 64 64 64\n", data_file="/dev/zero"),
        mha("detached_link_zero.mhd", base + "DimSize = 64 64 64\n", data_file="zero_mhd.raw"),
        mha("detached_fifo.mhd", base + "DimSize = 64 64 64\n", data_file="fifo_mhd.raw"),
        mha("detached_list.mhd", base + "DimSize = 64 64 64\n", data_file="LIST 2D\na.raw"),
    ]


def dicom_element(group, element, vr, value, length=None):
    value = value + (b"\0" if len(value) % 2 and vr in (b"UI", b"OB") else
                     b" " if len(value) % 2 else b"")
    n = len(value) if length is None else length
    tag = struct.pack("<HH", group, element)
    if vr in (b"OB", b"OW", b"OF", b"SQ", b"UT", b"UN"):
        return tag + vr + b"\0\0" + struct.pack("<I", n) + value
    return tag + vr + struct.pack("<H", n) + value


def dicom_slice(k, rows=8, cols=8, bits=16, pixel=None, pixel_length=None, extra=b""):
    e = dicom_element
    sop = b"1.2.826.0.1.3680043.2.1125.9.%d" % (k + 1)
    meta = (e(2, 1, b"OB", b"\0\1") + e(2, 2, b"UI", b"1.2.840.10008.5.1.4.1.1.2") +
            e(2, 3, b"UI", sop) + e(2, 0x10, b"UI", b"1.2.840.10008.1.2.1"))
    meta = e(2, 0, b"UL", struct.pack("<I", len(meta))) + meta
    if pixel is None:
        pixel = bytes(rows * cols * bits // 8)
    ds = (e(8, 0x16, b"UI", b"1.2.840.10008.5.1.4.1.1.2") + e(8, 0x18, b"UI", sop) +
          e(8, 0x60, b"CS", b"CT") + extra +
          e(0x20, 0xD, b"UI", b"1.2.826.0.1.3680043.2.1125.7") +
          e(0x20, 0xE, b"UI", b"1.2.826.0.1.3680043.2.1125.8") + e(0x20, 0x11, b"IS", b"1") +
          e(0x20, 0x13, b"IS", b"%d" % (k + 1)) + e(0x20, 0x32, b"DS", b"0\\0\\%d" % k) +
          e(0x20, 0x37, b"DS", b"1\\0\\0\\0\\1\\0") + e(0x28, 2, b"US", struct.pack("<H", 1)) +
          e(0x28, 4, b"CS", b"MONOCHROME2") + e(0x28, 0x10, b"US", struct.pack("<H", rows)) +
          e(0x28, 0x11, b"US", struct.pack("<H", cols)) + e(0x28, 0x30, b"DS", b"1\\1") +
          e(0x28, 0x100, b"US", struct.pack("<H", bits)) +
          e(0x28, 0x101, b"US", struct.pack("<H", bits)) +
          e(0x28, 0x102, b"US", struct.pack("<H", bits - 1)) +
          e(0x28, 0x103, b"US", struct.pack("<H", 0)) +
          e(0x7FE0, 0x10, b"OW" if bits > 8 else b"OB", pixel, pixel_length))
    return bytes(128) + b"DICM" + meta + ds


def dicom_cases(d):
    def series(name, damaged, slices=5, sparse_to=0):
        sd = os.path.join(d, name)
        os.makedirs(sd)
        for k in range(slices):
            write(os.path.join(sd, "s%03d.dcm" % k), damaged(k) if damaged else dicom_slice(k),
                  sparse_to if k == 2 else 0)
        return Case(name, "volume", sd)

    deep = b"".join(dicom_element(0x40, 0xA730, b"SQ", b"", 0xFFFFFFFF) +
                    struct.pack("<HHI", 0xFFFE, 0xE000, 0xFFFFFFFF) for _ in range(50000))
    cases = [
        series("dicom_valid_baseline", None),
        series("dicom_rows_65535", lambda k: dicom_slice(k, 65535, 65535, pixel=bytes(128))
               if k == 2 else dicom_slice(k)),
        series("dicom_all_rows_65535", lambda k: dicom_slice(k, 65535, 65535, pixel=bytes(128))),
        series("dicom_pixel_length_4GB", lambda k: dicom_slice(k, pixel_length=0xFFFFFFF0)
               if k == 2 else dicom_slice(k)),
        series("dicom_text_length_2GB", lambda k: dicom_slice(
            k, extra=dicom_element(0x8, 0x1030, b"UT", b"x" * 64, 0x7FFFFFF0))
            if k == 2 else dicom_slice(k)),
        series("dicom_bits32_40000sq", lambda k: dicom_slice(k, 40000, 40000, 32, bytes(256))),
        series("dicom_nested_sq_50000", lambda k: dicom_slice(k, extra=deep)
               if k == 2 else dicom_slice(k)),
        series("dicom_sparse_4GB_slice", None, sparse_to=4 * GB),
        series("dicom_1000_slices_of_1", lambda k: dicom_slice(k, 1, 1), slices=1000),
    ]
    fifo_dir = os.path.join(d, "dicom_with_fifo")
    series("dicom_with_fifo", None)
    specials(fifo_dir, ["fifo.dcm"])
    cases.append(Case("dicom_with_fifo", "volume", fifo_dir))
    return cases


def build(d, regressions):
    """Writes the corpus into directory d; returns its cases."""
    bomb_gz = compressed_zeros(GB, 31)
    bomb_zlib = compressed_zeros(GB, 15)
    cases = nrrd_cases(d, bomb_gz, bomb_gz) + nifti_cases(d, bomb_gz, bomb_gz)
    cases += metaimage_cases(d, bomb_zlib) + dicom_cases(d)
    cases += [Case(os.path.basename(p), "volume", p)
              for p in specials(d, ["fifo.nrrd", "fifo.nii", "zero.nrrd", "zero.nii.gz",
                                    "zero.mha", "dir.nii"])]
    cases += malformed_corpus_mesh.build(d, Case, write, specials)
    for p in sorted(glob.glob(os.path.join(regressions, "*", "*"))):
        kind = "mesh" if os.path.splitext(p)[1] in (".off", ".obj", ".ply", ".stl", ".vtk") \
            else "volume"
        cases.append(Case("fuzz/" + os.path.basename(p), kind, os.path.abspath(p)))
    return cases


VOLUME_EXTENSIONS = (".nrrd", ".nhdr", ".nii", ".nii.gz", ".mha", ".mhd")
MESH_EXTENSIONS = (".off", ".obj", ".ply", ".stl", ".vtk")
# Test fixtures the suite leaves behind: volume files, mesh files and DICOM directories.
FIXTURE_SUITES = ("hostile", "bad", "mesh", "vtk", "ascii", "detached", "gz", "metaio",
                  "offsets", "nonfinite", "headersize", "truncated")


def fixtures(tmp):
    """The newest fixture directory of each suite the tests leave in `tmp` (refine-test-*;
    kept only by a test run with REFINE_KEEP_TEST_FILES=1)."""
    newest = {}
    for d in glob.glob(os.path.join(tmp, "refine-test-*")):
        suite = d.rsplit("-", 1)[0].split("-", 3)[-1]
        if os.path.getmtime(d) > newest.get(suite, ("", 0))[1]:
            newest[suite] = (d, os.path.getmtime(d))
    cases = []
    for suite, (d, _) in sorted(newest.items()):
        for root, dirs, files in os.walk(d):
            if suite not in FIXTURE_SUITES and not any(f.endswith(".dcm") for f in files):
                continue
            if any(f.endswith(".dcm") for f in files):
                cases.append(Case("fixture/%s/%s" % (suite, os.path.relpath(root, d)), "volume",
                                  root, 0, True))
                continue
            for f in sorted(files):
                p = os.path.join(root, f)
                if not os.path.isfile(p) or f.startswith("out"):
                    continue
                kind = "volume" if f.endswith(VOLUME_EXTENSIONS) else \
                    "mesh" if f.endswith(MESH_EXTENSIONS) else None
                if kind:
                    cases.append(Case("fixture/%s/%s" % (suite, f), kind, p, 0, True))
    return cases
