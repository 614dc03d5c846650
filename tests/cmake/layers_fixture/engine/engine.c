int fx_engine(void) { return 1; }
