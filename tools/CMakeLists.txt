# host-only programs
