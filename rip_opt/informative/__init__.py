"""rip_opt.informative."""
