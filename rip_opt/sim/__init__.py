"""rip_opt.sim."""
