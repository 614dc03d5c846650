int fx_native(void) { return 3; }
