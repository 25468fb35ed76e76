"""The science of the paper's tables: the analytic relations (eqs 12-34), the power of the
tests (section 3), the cumulant fit (section 4.1), the checks and the known answer."""
