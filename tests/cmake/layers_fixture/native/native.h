int fx_native(void);
