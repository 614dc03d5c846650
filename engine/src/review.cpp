// review.cpp - see aff/review.h (implementation pending)
