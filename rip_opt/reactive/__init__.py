"""rip_opt.reactive."""
