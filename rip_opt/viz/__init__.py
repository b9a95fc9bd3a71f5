"""rip_opt.viz."""
