#include "../native/native.h"
int fx_web2(void) { return fx_native(); }
