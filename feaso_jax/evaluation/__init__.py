"""PFEM, the parallel fitness evaluation (paper section 4.2): a generation's matches laid out,
padded, sharded over devices and processes, played as one batch, and reduced to fitness."""
