int fx_shared(void) { return 2; }
