# protocol codec library: see firmware/protocol
