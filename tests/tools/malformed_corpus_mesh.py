"""The malformed meshes of tests/tools/malformed_memory.py: OFF, OBJ, PLY (ASCII and binary),
STL (ASCII and binary), legacy VTK (4.2 and 5.1, ASCII and binary), an unsupported .vtp."""
import os
import struct

GB = 1 << 30
MB = 1 << 20

TET_OFF = b"OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n"
TET_V = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n"
VTK_HEAD = b"# vtk DataFile Version 4.2\nx\nASCII\nDATASET POLYDATA\n"
VTK5_HEAD = b"# vtk DataFile Version 5.1\nx\nASCII\nDATASET POLYDATA\n"
VTK_TET_POINTS = b"POINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\n"


def ply_head(fmt, vertices, faces, count_type="uchar", index_type="int", extra=b""):
    return (b"ply\nformat %s 1.0\nelement vertex %d\nproperty float x\nproperty float y\n"
            b"property float z\n%selement face %d\nproperty list %s %s vertex_indices\n"
            b"end_header\n" % (fmt.encode(), vertices, extra, faces, count_type.encode(),
                               index_type.encode()))


def stl_binary(count, records, header=b"binary"):
    record = struct.pack("<12fH", *([0.0] * 3 + [0, 0, 0, 1, 0, 0, 0, 1, 0]), 0)
    return header.ljust(80, b" ") + struct.pack("<I", count) + record * records


def build(d, Case, write, specials):
    def mesh(name, data, sparse_to=0, need=0):
        return Case(name, "mesh", write(os.path.join(d, name), data, sparse_to), need)

    tet_ply_binary = ply_head("binary_little_endian", 4, 4) + struct.pack(
        "<12f", 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1) + b"".join(
        struct.pack("<B3i", 3, *f) for f in ((0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)))
    cases = [
        mesh("counts_2p31.off", b"OFF\n2147483648 1 0\n0 0 0\n"),
        mesh("counts_negative.off", b"OFF\n-1 -1 0\n"),
        mesh("sparse_4GB_counts_2p31.off", b"OFF\n2147483648 1 0\n", 4 * GB),
        mesh("sparse_4GB_plausible.off", TET_OFF, 4 * GB),
        mesh("face_index_2p31.off", TET_OFF[:-8] + b"3 1 2 2147483648\n"),
        mesh("face_degree_2p31.off", TET_OFF[:-8] + b"2147483647 1 2 3\n"),
        mesh("one_9MB_line.off", b"OFF\n4 4 0\n" + b"0" * (9 * MB)),
        mesh("9MB_nul.off", b"OFF\n4 4 0\n" + bytes(9 * MB)),
        mesh("4M_tokens_one_line.off", b"OFF\n4 4 0\n" + b"1 " * (4 * MB)),
        mesh("4M_lines.off", b"OFF\n4 4 0\n" + b"1\n" * (4 * MB)),
        mesh("face_of_3M_indices.off",
             TET_OFF[:-8] + b"%d " % (3 * MB + 1) + b"1 2 3 " * MB + b"9\n"),
        mesh("face_2p31.obj", TET_V + b"f 1 2 2147483648\n"),
        mesh("face_minus_2p31.obj", TET_V + b"f 1 2 -2147483648\n"),
        mesh("polygon_of_4M.obj", TET_V + b"f " + b"1 2 3 4 " * MB + b"\n"),
        mesh("1M_vertices_no_face.obj", b"v 0 0 0\n" * MB),
        mesh("4M_lines.obj", b"#\n" * (4 * MB) + TET_V + b"f 1 2 3\n"),
        mesh("sparse_4GB.obj", TET_V + b"f 1 2 3\nf 1 3 4\n", 4 * GB),
        mesh("vertex_2p32m1_ascii.ply", ply_head("ascii", 4294967295, 1) + b"0 0 0\n"),
        mesh("face_2p32m1_binary.ply", ply_head("binary_little_endian", 4, 4294967295) +
             bytes(100)),
        mesh("list_uint_4e9.ply", ply_head("binary_little_endian", 4, 4, "uint") +
             tet_ply_binary[len(ply_head("binary_little_endian", 4, 4)):][:48] +
             struct.pack("<I", 4000000000) + bytes(64)),
        mesh("list_float_nan.ply", ply_head("binary_little_endian", 4, 1, "float") +
             bytes(48) + struct.pack("<f", float("nan")) + bytes(12)),
        mesh("element_no_props_9M.ply", ply_head("binary_little_endian", 4, 4,
                                                 extra=b"element junk 9000000\n") +
             bytes(9 * MB)),
        mesh("header_9MB_no_end.ply", b"ply\nformat ascii 1.0\n" + b"comment x\n" * (MB)),
        # Binary data is read whole before its end is judged, as a valid file of that size is.
        mesh("sparse_4GB_plausible.ply", tet_ply_binary, 4 * GB, need=4 * GB),
        mesh("sparse_4GB_counts_fit.ply", ply_head("binary_little_endian", 10000000, 1),
             4 * GB, need=4 * GB + 10000000 * 24),
        mesh("count_2p32m1.stl", stl_binary(0xFFFFFFFF, 1)),
        mesh("count_more_than_file.stl", stl_binary(1000, 10)),
        mesh("count_less_than_file.stl", stl_binary(1, 100)),
        mesh("solid_header_count_off.stl", stl_binary(7, 200000, b"solid binary")),
        mesh("sparse_4GB_ascii.stl", b"solid x\n", 4 * GB),
        mesh("sparse_4GB_binary.stl", stl_binary(3, 3), 4 * GB),
        mesh("700k_vertices_no_endloop.stl", b"solid x\n" + b"vertex 0 0 0\n" * 700000),
        mesh("points_2p31.vtk", VTK_HEAD + b"POINTS 2147483648 float\n0 0 0\n"),
        mesh("cell_size_minus1.vtk", VTK_HEAD + VTK_TET_POINTS + b"POLYGONS 2 8\n-1 0 2 1\n"
             b"3 0 1 3\n"),
        mesh("cell_size_2p31.vtk", VTK_HEAD + VTK_TET_POINTS + b"POLYGONS 1 4\n2147483648 0 "
             b"2 1\n"),
        mesh("polygons_2p31.vtk", VTK_HEAD + VTK_TET_POINTS +
             b"POLYGONS 2147483647 2147483647\n3 0 1 2\n"),
        mesh("offsets_jump_back.vtk", VTK5_HEAD + VTK_TET_POINTS + b"POLYGONS 5 12\n"
             b"OFFSETS vtktypeint64\n0 12 0 12 12\nCONNECTIVITY vtktypeint64\n" +
             b"0 2 1 0 1 3 0 3 2 1 2 3\n"),
        mesh("offsets_many_back_1MB.vtk", VTK5_HEAD + VTK_TET_POINTS + b"POLYGONS %d 65536\n"
             b"OFFSETS vtktypeint64\n" % (2 * 65536 + 1) + b"0 65536 " * 65536 + b"65536\n"
             b"CONNECTIVITY vtktypeint64\n" + b"0 " * 65536 + b"\n"),
        mesh("field_tuples_2p31.vtk", VTK_HEAD + b"FIELD f 1\na 1 2147483648 float\n0\n"),
        mesh("field_string_len_2p60.vtk", VTK_HEAD.replace(b"ASCII", b"BINARY") +
             b"FIELD f 1\na 1 1 string\n" + bytes([0x0F]) + b"\xff" * 7 + b"\n"),
        mesh("strip_of_2M.vtk", VTK_HEAD + VTK_TET_POINTS + b"TRIANGLE_STRIPS 1 %d\n%d " %
             (2 * MB + 2, 2 * MB + 1) + b"0 1 2 3 " * (MB // 2) + b"9\n"),
        mesh("metadata_9MB.vtk", VTK_HEAD + b"METADATA\n" + b"INFORMATION 1\n" * (MB // 2)),
        mesh("points_fit_9MB_zeros.vtk", VTK_HEAD + b"POINTS 1500000 float\n" + b"0 " * (9 * MB //
                                                                                       2)),
        mesh("sparse_4GB.vtk", VTK_HEAD + VTK_TET_POINTS, 4 * GB),
        mesh("unsupported.vtp", b"<VTKFile type='PolyData'/>\n"),
    ]
    cases += [Case(os.path.basename(p), "mesh", p)
              for p in specials(d, ["fifo.off", "fifo.stl", "zero.off", "zero.stl", "zero.ply",
                                    "zero.vtk", "dir.obj"])]
    return cases
