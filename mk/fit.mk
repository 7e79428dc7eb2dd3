# edl-fit solves its sparse least-squares problems with SuiteSparseQR (SPQR,
# C interface over the long-index CHOLMOD).
$(BUILD)/bin/edl-fit: TOOL_LIBS := -lspqr -lcholmod -lsuitesparseconfig
