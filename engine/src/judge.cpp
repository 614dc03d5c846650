// judge.cpp - see aff/judge.h (implementation pending)
