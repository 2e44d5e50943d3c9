#pragma once
// `refine-mesh qc-index DIR... -o PAGE`: the batch index over runs' --qc directories.

// argv[0] is "qc-index". Returns the exit code.
int run_qc_index(int argc, char** argv);
