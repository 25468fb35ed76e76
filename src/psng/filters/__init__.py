"""The filters and the statistics of a filtered map: the Mexican Hat Wavelet Family and its
optimal scales (eqs 1-7), the cumulants, skewness and kurtosis (eqs 8-9)."""
