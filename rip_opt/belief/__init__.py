"""rip_opt.belief."""
