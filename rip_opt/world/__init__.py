"""rip_opt.world."""
