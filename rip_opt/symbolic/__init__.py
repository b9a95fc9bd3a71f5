"""rip_opt.symbolic."""
